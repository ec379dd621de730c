#pragma once
/// @file declaration.hpp
/// The closed loop, declared once (SPEC §5): which topics exist (message type, QoS profile of
/// deploy/fastdds/profiles.xml), which nodes run (the rig, the six brain regions, the gateway,
/// the episode monitor, the bring-up driver) and which topic each of their ports reads or
/// writes. The brain regions' ports are those their interfaces declare (regions/interfaces.hpp);
/// this file only binds them to topics. Every runner takes its wiring from here: the services
/// (their readers and writers), `neuroservo launch --check` (a launch file against this), and
/// the in-process loop of evaluation/ (which steps the same nodes in the same order).
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/task/task.hpp>

namespace neuroservo::loop {

/// A topic of the loop.
struct Topic {
  std::string name;     ///< without the rt/ prefix (common/dds adds it)
  std::string message;  ///< message type (idl/), e.g. "Torque"
  std::string qos;      ///< QoS profile name (deploy/fastdds/profiles.xml)
};

/// A node's port bound to a topic.
struct Binding {
  std::string port;   ///< the port's name in its node (regions::Port::name for a region)
  std::string topic;  ///< Topic::name
  std::string qos;    ///< the topic's QoS profile
  std::string message;
  /// Outputs: whether a launch must run a reader of it (rig/truth and rig/frames are offered to
  /// whoever wants them; health is read by tools).
  bool needs_reader = true;
};

/// A node: one process (service) of a launch, or one stage of the in-process loop.
struct Node {
  std::string name;        ///< service name, e.g. "pfc_plan"
  std::string executable;  ///< e.g. "neuroservo-pfc_plan", or "neuroservo calibrate"
  std::vector<Binding> inputs, outputs;
  bool region = false;  ///< a brain region: it has backends (regions/backends.hpp)
  bool member = false;  ///< one process per ensemble member (pfc_predict)
  /// Not part of every loop: the episode monitor, and the bring-up driver and `neuroservo
  /// calibrate`, which stand in pfc_plan's place.
  bool optional = false;
};

/// The topology of SPEC §5, the same for every deployment.
class Declaration {
 public:
  /// The loop's topics and nodes (built once; the regions' ports from regions/interfaces.hpp).
  static const Declaration& get();

  const std::vector<Topic>& topics() const { return topics_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  /// Throw std::out_of_range naming what is unknown.
  const Topic& topic(std::string_view name) const;
  const Node& node(std::string_view name) const;
  const Binding& input(std::string_view node, std::string_view port) const;
  const Binding& output(std::string_view node, std::string_view port) const;
  /// The order in which one lockstep step runs the loop's nodes (optional ones left out): every
  /// node after the writers of its per-step inputs, the rig first (its input, the command, is the
  /// previous step's), ties in declaration order. The in-process loop runs its stages in this
  /// order (tests/evaluation checks it).
  std::vector<std::string> step_order() const;
  /// The node run by executable `exe` (a path or a bare name; for the `neuroservo` CLI, its
  /// sub-command `first_arg`), nullptr when none.
  const Node* node_of_executable(std::string_view exe, std::string_view first_arg = {}) const;

 private:
  Declaration();
  std::vector<Topic> topics_;
  std::vector<Node> nodes_;
};

/// What a deployment adds to the topology: how many members the ensemble has and the task.
struct Shape {
  int members = 3;        ///< pfc_predict processes = pfc_summary's expected members, >= 1
  task::TaskParams task;  ///< s_T, τ_max: the rig's task, published on task/goal
};

}  // namespace neuroservo::loop
