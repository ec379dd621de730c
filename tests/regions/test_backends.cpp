// Region interfaces and backends (regions/interfaces.hpp, backends.hpp): the one constructor of
// regions, its backend choice and its errors, and the lockstep contract of the interfaces.
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>

#include <gtest/gtest.h>

#include <functional>

using namespace neuroservo;

namespace {

io::ConfigReader yaml(const std::string& text, const std::string& file) {
  return io::ConfigReader::from_string(text, file);
}

std::string config_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "(no io::ConfigError)";
}

}  // namespace

TEST(Backends, SnnIsRefusedNamingTheFileAndTheKeyUntilItExists) {
  // pfc_plan has its snn backend (planning_snn.hpp): without a model the file is refused.
  auto r = yaml("backend: snn\n", "deploy/x/pfc_plan.yaml");
  const std::string m = config_error([&] { regions::load_planning_config(r); });
  EXPECT_NE(m.find("deploy/x/pfc_plan.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("'model' is required with backend: snn"), std::string::npos) << m;
  // The summary has its snn backend now (regions/summary_snn.hpp): it needs its model file.
  auto s = yaml("backend: snn\n", "summary.yaml");
  EXPECT_NE(config_error([&] { regions::load_prediction_summary_config(s); })
                .find("summary.yaml: key 'model' is required with backend: snn"),
            std::string::npos);
}

TEST(Backends, AnUnknownBackendListsTheAllowedValues) {
  auto r = yaml("backend: fast\n", "pfc_predict.yaml");
  const std::string m = config_error([&] { regions::load_prediction_member_config(r); });
  EXPECT_NE(m.find("pfc_predict.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("'backend'"), std::string::npos) << m;
  EXPECT_NE(m.find("teacher"), std::string::npos) << m;
  EXPECT_NE(m.find("snn"), std::string::npos) << m;
}

TEST(Backends, TheTeacherBackendIsTheDefaultAndTheFactoryBuildsIt) {
  auto r = yaml("member: 2\nhorizon: 4\n", "pfc_predict.yaml");
  const auto mc = regions::load_prediction_member_config(r);
  EXPECT_EQ(mc.backend.backend, regions::Backend::teacher);
  const auto p = regions::make_predictor(mc);
  EXPECT_NE(dynamic_cast<const regions::PredictionMemberTeacher*>(p.get()), nullptr);
  EXPECT_EQ(p->member(), 2);
  EXPECT_EQ(p->horizon(), 4);
  EXPECT_TRUE(p->step(0, Eigen::Vector3d(1, 2, 3), true).size() == 4);
}

TEST(Backends, TheTaskSetsTheCerebellumsThreshold) {
  regions::CerebellumConfig c;
  task::TaskParams task;
  task.s_T = 300.0;
  const auto cb = regions::make_cerebellum(c, task);
  // r = 350: inside the default 400 µm region, outside this task's 300 µm one.
  EXPECT_FALSE(cb->step(0, Eigen::Vector3d(350, 0, 0), true).active);
  task.s_T = 400.0;
  cb->set_task(task);
  EXPECT_TRUE(cb->step(1, Eigen::Vector3d(350, 0, 0), true).active);
  task.s_T = 0;
  EXPECT_THROW(cb->set_task(task), std::invalid_argument);
}

namespace {
/// A V1 backend that counts its work, to check the interface's lockstep contract.
class CountingV1 final : public regions::PrimaryVisualCortex {
 public:
  int computed = 0, resets = 0;
  void reset() override { ++resets; }

 protected:
  regions::VisualState compute(const cv::Mat&, const cv::Mat&) override {
    regions::VisualState s;
    s.x.setConstant(++computed);
    return s;
  }
};
}  // namespace

TEST(Interfaces, ARepublishedStepGetsTheSameAnswerAndAnEarlierStepANewEpisode) {
  CountingV1 v1;
  const cv::Mat f;
  EXPECT_EQ(v1.step(5, f, f).x[0], 1);
  EXPECT_EQ(v1.step(5, f, f).x[0], 1);  // re-published: not computed again
  EXPECT_EQ(v1.computed, 1);
  EXPECT_EQ(v1.step(6, f, f).x[0], 2);
  EXPECT_EQ(v1.resets, 0);
  EXPECT_EQ(v1.step(0, f, f).x[0], 3);  // a new episode
  EXPECT_EQ(v1.resets, 1);
}
