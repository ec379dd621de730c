#pragma once
/// @file convert.hpp
/// The one set of conversions between the messages (idl/) and the paper's vectors and the
/// regions' values (task/vectors.hpp, regions/interfaces.hpp). Services and tests convert only
/// through these, so a message layout is spelled out here and nowhere else.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/regions/shadow.hpp>
#include <neuroservo/task/task.hpp>
#include <neuroservo/task/vectors.hpp>

namespace neuroservo::msg {

/// x_t from a message's 12 entries (ObjectState.x, Goal.x_d, RigTruth.x) and back.
task::StateX to_state(const std::array<double, 12>& x);
void put_state(const task::StateX& x, std::array<double, 12>& out);
/// τ from a message's 10 entries (Torque.tau, Command.tau, RigTruth.drive) and back.
task::Drive to_drive(const std::array<double, 10>& tau);
void put_drive(const task::Drive& tau, std::array<double, 10>& out);

/// v1/state.
ObjectState to_message(const regions::VisualState& v, const MessageHeader& header);
regions::VisualState from_message(const ObjectState& m);
/// vh/distance (the reconstructed cylinders are not carried).
Distance to_message(const regions::DistanceEstimate& d, const MessageHeader& header);
regions::DistanceEstimate from_message(const Distance& m);
/// pfc/prediction/member: q vectors, row-major.
MemberPrediction to_message(const std::vector<Eigen::Vector3d>& prediction, int member,
                            int horizon, const MessageHeader& header);
std::vector<Eigen::Vector3d> prediction_of(const MemberPrediction& m);
/// pfc/prediction (SummaryOut.complete is not carried: the receiver sees `members`).
PredictionSummary to_message(const regions::SummaryOut& s, const MessageHeader& header);
regions::SummaryOut from_message(const PredictionSummary& m);
/// pfc/torque, cerebellum/torque.
Torque to_torque(const task::Drive& tau, bool active, const MessageHeader& header);
/// task/goal: x_d and the task.
Goal to_goal(const task::StateX& x_d, const task::TaskParams& task, const MessageHeader& header);
task::TaskParams task_of(const Goal& g);
/// <region>/shadow: one step of a shadowed region (names cut to the message's 32 characters).
Shadow to_message(const regions::ShadowRecord& r, const std::string& region,
                  const MessageHeader& header);

}  // namespace neuroservo::msg
