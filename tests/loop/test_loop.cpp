// The loop declaration (common/loop) and the paper's vectors (common/task): the wiring every
// runner takes is consistent, and the typed vectors lay their entries out as SPEC §1 says.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/task/task.hpp>
#include <neuroservo/task/vectors.hpp>

using namespace neuroservo;

TEST(LoopDeclaration, EveryInputOfTheTeacherLoopHasAWriterAndEveryOutputAReader) {
  const auto& d = loop::Declaration::get();
  std::map<std::string, int> writers, readers;
  for (const auto& n : d.nodes()) {
    if (n.optional) continue;  // monitor, driver, calibrate: not part of every loop
    for (const auto& b : n.outputs) ++writers[b.topic];
    for (const auto& b : n.inputs) ++readers[b.topic];
  }
  for (const auto& n : d.nodes()) {
    if (n.optional) continue;
    for (const auto& b : n.inputs) EXPECT_EQ(writers[b.topic], 1) << n.name << " reads " << b.topic;
    for (const auto& b : n.outputs)
      if (b.needs_reader) EXPECT_GE(readers[b.topic], 1) << n.name << " writes " << b.topic;
  }
}

TEST(LoopDeclaration, BindingsCarryTheirTopicsTypeAndQos) {
  const auto& d = loop::Declaration::get();
  for (const auto& n : d.nodes())
    for (const auto* ports : {&n.inputs, &n.outputs})
      for (const auto& b : *ports) {
        const loop::Topic& t = d.topic(b.topic);
        EXPECT_EQ(b.message, t.message) << n.name << "." << b.port;
        EXPECT_EQ(b.qos, t.qos) << n.name << "." << b.port;
      }
  // A region's ports are its interface's, in order.
  const auto& v1 = d.node("v1");
  ASSERT_EQ(v1.inputs.size(), regions::PrimaryVisualCortex::kInputs.size());
  EXPECT_EQ(v1.inputs[0].port, regions::PrimaryVisualCortex::kInputs[0].name);
  EXPECT_EQ(d.input("pfc_plan", "goal").topic, "task/goal");
  EXPECT_EQ(d.input("pfc_plan", "goal").qos, "latched");
  EXPECT_EQ(d.output("cerebellum", "torque").topic, "cerebellum/torque");
  EXPECT_TRUE(d.node("pfc_predict").member);
}

TEST(LoopDeclaration, UnknownNamesAreNamed) {
  const auto& d = loop::Declaration::get();
  try {
    d.input("pfc_plan", "frames");
    FAIL() << "no throw";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("pfc_plan has no input port 'frames'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(d.node("v2"), std::out_of_range);
  EXPECT_EQ(d.node_of_executable("/usr/local/bin/neuroservo-vh")->name, "vh");
  EXPECT_EQ(d.node_of_executable("neuroservo", "calibrate")->name, "calibrate");
  EXPECT_EQ(d.node_of_executable("neuroservo", "eval"), nullptr);
}

TEST(TaskVectors, StateEntriesAreInSpecOrder) {
  // x = [u_a1, v_a1, u_a2, v_a2, u_b1, v_b1, u_b2, v_b2, α_a1, α_a2, α_b1, α_b2]
  task::StateX x;
  for (int i = 0; i < 12; ++i) x[i] = i;
  EXPECT_EQ(x.u(task::kObjectA, task::kCamera1), 0);
  EXPECT_EQ(x.v(task::kObjectA, task::kCamera2), 3);
  EXPECT_EQ(x.u(task::kObjectB, task::kCamera1), 4);
  EXPECT_EQ(x.v(task::kObjectB, task::kCamera2), 7);
  EXPECT_EQ(x.alpha(task::kObjectA, task::kCamera2), 9);
  EXPECT_EQ(x.alpha(task::kObjectB, task::kCamera1), 10);
  EXPECT_EQ(x.uv(task::kObjectB, task::kCamera2), Eigen::Vector2d(6, 7));
  EXPECT_EQ(x.positions(task::kObjectB), Eigen::Vector4d(4, 5, 6, 7));
  EXPECT_EQ(x.angles(task::kObjectA), Eigen::Vector2d(8, 9));
  EXPECT_EQ(task::view(task::kObjectB, task::kCamera1), 2);  // a1, a2, b1, b2
  EXPECT_FALSE(task::StateX::unknown().view_finite(0, 0));
  // Arithmetic stays Eigen's.
  const task::StateX d = x - x;
  EXPECT_EQ(d.norm(), 0.0);
}

TEST(TaskVectors, RepulsionDrivePushesTheObjectsApart) {
  // SPEC §1: τ = [−τ̃; +τ̃; 0₄] moves a along −s and b along +s, so r = |p_b − p_a| grows.
  const Eigen::Vector3d s(100, -50, 20);  // p_b − p_a
  const task::Drive tau = task::Drive::repulsion(s.normalized());
  const double dt = 0.1;
  const Eigen::Vector3d a = tau.translation(task::kObjectA) * dt;
  const Eigen::Vector3d b = tau.translation(task::kObjectB) * dt;
  EXPECT_GT((s + b - a).norm(), s.norm());
  EXPECT_EQ(tau.rotation(task::kObjectA).norm(), 0.0);
  EXPECT_EQ(tau.rotation(task::kObjectB).norm(), 0.0);
}

TEST(TaskParams, BadValuesNameTheField) {
  task::TaskParams t;
  t.tau_max = 0;
  try {
    t.validate("rig.yaml: task");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig.yaml: task.tau_max must be > 0 and finite, got 0"),
              std::string::npos)
        << e.what();
  }
}
