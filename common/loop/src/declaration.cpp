#include "neuroservo/loop/declaration.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::loop {

namespace {

/// The topics of SPEC §5 and their QoS profiles (deploy/fastdds/profiles.xml).
std::vector<Topic> make_topics() {
  return {
      {"rig/frames", "CameraPair", "frames"},
      {"rig/truth", "RigTruth", "state"},
      {"task/goal", "Goal", "latched"},
      {"v1/state", "ObjectState", "state"},
      {"vh/distance", "Distance", "state"},
      {"pfc/prediction/member", "MemberPrediction", "member"},  // + liveliness
      {"pfc/prediction", "PredictionSummary", "state"},
      {"pfc/torque", "Torque", "control"},
      {"cerebellum/torque", "Torque", "control"},
      {"gateway/command", "Command", "control"},
      // Every service's health (service::HealthReporter), read by tools and people.
      {"health", "Health", "latched"},
      // A region run with `shadow: teacher` (regions/shadow.hpp): its network beside its teacher.
      // Nothing in the loop reads them; tools, people and recordings do.
      {"v1/shadow", "Shadow", "state"},
      {"vh/shadow", "Shadow", "state"},
      {"pfc_predict/shadow", "Shadow", "state"},
      {"pfc_summary/shadow", "Shadow", "state"},
      {"pfc_plan/shadow", "Shadow", "state"},
      {"cerebellum/shadow", "Shadow", "state"},
  };
}

struct PortTopic {
  std::string_view port, topic;
  bool needs_reader = true;
};

}  // namespace

Declaration::Declaration() : topics_(make_topics()) {
  auto bind = [&](const std::string& node, const std::vector<PortTopic>& ports,
                  std::vector<Binding>& out) {
    for (const auto& p : ports) {
      const Topic& t = topic(p.topic);
      out.push_back({std::string(p.port), t.name, t.qos, t.message, p.needs_reader});
    }
  };
  // A region's ports come from its interface; a port the binding table lacks (or a binding of a
  // port the interface lacks, or of another message type) is a programming error caught here.
  auto region = [&](const auto& inputs, const auto& outputs, std::string_view name,
                    const std::vector<PortTopic>& in, const std::vector<PortTopic>& out,
                    bool member = false) {
    Node n;
    n.name = std::string(name);
    n.executable = "neuroservo-" + n.name;
    n.region = true;
    n.member = member;
    bind(n.name, in, n.inputs);
    bind(n.name, out, n.outputs);
    auto check = [&](const auto& declared, const std::vector<Binding>& bound) {
      if (declared.size() != bound.size())
        throw std::logic_error("loop declaration: " + n.name + " binds " +
                               std::to_string(bound.size()) + " ports, its interface declares " +
                               std::to_string(declared.size()));
      for (std::size_t i = 0; i < bound.size(); ++i)
        if (declared[i].name != bound[i].port || declared[i].message != bound[i].message)
          throw std::logic_error("loop declaration: " + n.name + " port " + bound[i].port +
                                 " does not match its interface");
    };
    check(inputs, n.inputs);
    check(outputs, n.outputs);
    nodes_.push_back(std::move(n));
  };
  auto other = [&](std::string name, std::string exe, const std::vector<PortTopic>& in,
                   const std::vector<PortTopic>& out, bool optional = false) {
    Node n;
    n.name = std::move(name);
    n.executable = std::move(exe);
    n.optional = optional;
    bind(n.name, in, n.inputs);
    bind(n.name, out, n.outputs);
    nodes_.push_back(std::move(n));
  };
  using namespace regions;
  other("rig", "neuroservo-rig", {{"command", "gateway/command"}},
        {{"frames", "rig/frames", false}, {"truth", "rig/truth", false}, {"goal", "task/goal"}});
  region(PrimaryVisualCortex::kInputs, PrimaryVisualCortex::kOutputs, PrimaryVisualCortex::kName,
         {{"frames", "rig/frames"}}, {{"state", "v1/state"}});
  region(HighVisualCortex::kInputs, HighVisualCortex::kOutputs, HighVisualCortex::kName,
         {{"state", "v1/state"}}, {{"distance", "vh/distance"}});
  region(Predictor::kInputs, Predictor::kOutputs, Predictor::kName,
         {{"distance", "vh/distance"}}, {{"prediction", "pfc/prediction/member"}}, true);
  region(PredictionSummariser::kInputs, PredictionSummariser::kOutputs,
         PredictionSummariser::kName, {{"members", "pfc/prediction/member"}},
         {{"summary", "pfc/prediction"}});
  region(Planning::kInputs, Planning::kOutputs, Planning::kName,
         {{"state", "v1/state"}, {"goal", "task/goal"}, {"summary", "pfc/prediction"}},
         {{"torque", "pfc/torque"}});
  region(Cerebellum::kInputs, Cerebellum::kOutputs, Cerebellum::kName,
         {{"distance", "vh/distance"}, {"goal", "task/goal"}}, {{"torque", "cerebellum/torque"}});
  // The gateway's inputs are its config's `inputs` list (gateway.yaml); these are the loop's.
  other("gateway", "neuroservo-gateway",
        {{"plan", "pfc/torque"}, {"reactive", "cerebellum/torque"}, {"goal", "task/goal"}},
        {{"command", "gateway/command"}});
  other("episode_monitor", "neuroservo-episode-monitor",
        {{"truth", "rig/truth"}, {"goal", "task/goal"}}, {}, true);
  // Bring-up (deploy/bringup.yaml): a scripted driver in pfc_plan's place.
  other("driver", "neuroservo-driver", {{"truth", "rig/truth"}}, {{"torque", "pfc/torque"}}, true);
  // Calibration (deploy/calibrate.yaml): `neuroservo calibrate` in pfc_plan's place, watching V1.
  other("calibrate", "neuroservo calibrate", {{"state", "v1/state"}, {"command", "gateway/command"}},
        {{"torque", "pfc/torque"}}, true);
  // Recordings (MCAP): `neuroservo record` reads every topic it is given (launch --check takes
  // them all as optional: a recorder records what runs); `neuroservo replay` stands in the rig's
  // place, publishing a recording's frames, truth and goal (deploy/record.yaml, replay.yaml).
  std::vector<PortTopic> every;
  for (const auto& t : topics_) every.push_back({t.name, t.name});
  other("record", "neuroservo record", every, {}, true);
  other("replay", "neuroservo replay", {},
        {{"frames", "rig/frames", false}, {"truth", "rig/truth", false}, {"goal", "task/goal", false}},
        true);
}

const Declaration& Declaration::get() {
  static const Declaration d;
  return d;
}

const Topic& Declaration::topic(std::string_view name) const {
  for (const auto& t : topics_)
    if (t.name == name) return t;
  throw std::out_of_range("loop declaration: no topic '" + std::string(name) + "'");
}

const Node& Declaration::node(std::string_view name) const {
  for (const auto& n : nodes_)
    if (n.name == name) return n;
  throw std::out_of_range("loop declaration: no node '" + std::string(name) + "'");
}

namespace {
const Binding& find_port(const Node& n, const std::vector<Binding>& ports, std::string_view port,
                         const char* what) {
  for (const auto& b : ports)
    if (b.port == port) return b;
  throw std::out_of_range("loop declaration: " + n.name + " has no " + what + " port '" +
                          std::string(port) + "'");
}
}  // namespace

const Binding& Declaration::input(std::string_view node_name, std::string_view port) const {
  const Node& n = node(node_name);
  return find_port(n, n.inputs, port, "input");
}

const Binding& Declaration::output(std::string_view node_name, std::string_view port) const {
  const Node& n = node(node_name);
  return find_port(n, n.outputs, port, "output");
}

std::vector<std::string> Declaration::step_order() const {
  std::vector<const Node*> todo;
  for (const auto& n : nodes_)
    if (!n.optional) todo.push_back(&n);
  std::vector<std::string> order;
  std::vector<std::string> written;  // topics written by the nodes already ordered
  auto ready = [&](const Node& n) {
    if (n.name == "rig") return true;  // its command is the previous step's
    for (const auto& b : n.inputs) {
      if (topic(b.topic).qos == "latched") continue;  // a held state, not this step's sample
      bool has_writer = false;
      for (const auto* m : todo) has_writer |= m != &n && [&] {
        for (const auto& o : m->outputs) if (o.topic == b.topic) return true;
        return false;
      }();
      if (has_writer) return false;  // its writer has not run yet
    }
    return true;
  };
  while (!todo.empty()) {
    auto it = std::find_if(todo.begin(), todo.end(), [&](const Node* n) { return ready(*n); });
    if (it == todo.end()) throw std::logic_error("loop declaration: a cycle without the rig");
    order.push_back((*it)->name);
    todo.erase(it);
  }
  return order;
}

const Node* Declaration::node_of_executable(std::string_view exe,
                                           std::string_view first_arg) const {
  std::string base = std::filesystem::path(std::string(exe)).filename().string();
  if (base == "neuroservo") base += " " + std::string(first_arg);  // a CLI sub-command
  for (const auto& n : nodes_)
    if (n.executable == base) return &n;
  return nullptr;
}

}  // namespace neuroservo::loop
