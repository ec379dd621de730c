// `neuroservo train cerebellum --ppo` at real size (label slow, a minute or two on two cores):
// the shipped compact cerebellum fine-tuned on 512 intrusion episodes of the in-process loop must
// do better on held-out episodes than before: a higher mean return (eq. 7's reward), and no more
// collisions.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include <neuroservo/snn/model_file.hpp>

#include "../support/cli.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;

TEST(TrainPpoSlow, FineTuningTheShippedCerebellumOnTheLoopRaisesTheHeldOutReturn) {
  const fs::path dir =
      fs::temp_directory_path() / ("neuroservo_test_train_ppo_slow_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "cb_ppo.nsm").string();
  const auto r = neuroservo::testing::run_neuroservo(
      "train cerebellum --ppo --from " NEUROSERVO_SOURCE_DIR "/models/cerebellum_compact.nsm "
      "--env loop --episodes 512 --eval-episodes 100 -j 2 --out " + out);
  ASSERT_EQ(r.rc, 0) << r.output;
  const auto held_out = snn::load_model(out, "cerebellum").provenance.metrics.at("ppo").at("held_out");
  ASSERT_EQ(held_out.size(), 3u);
  const auto& before = held_out[0];
  const auto& after = held_out[1];
  EXPECT_GT(after.at("mean_return").get<double>(), before.at("mean_return").get<double>())
      << r.output;
  EXPECT_LE(after.at("collision_steps").get<int>(), before.at("collision_steps").get<int>())
      << r.output;
  fs::remove_all(dir);
}
