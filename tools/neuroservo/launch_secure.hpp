#pragma once
/// @file launch_secure.hpp
/// `neuroservo launch FILE --secure [DIR]`: every service runs as a DDS Security participant
/// with its own credentials, DIR/<service name>/ (deploy/security/make-credentials makes them).
/// Kept apart from the launcher proper: it only checks the launch and sets each service's
/// $NEUROSERVO_DDS_SECURITY.
#include <string>

#include "launcher.hpp"

namespace neuroservo::launch {

/// DIR when given, else build/security of the neuroservo home's source tree (where
/// make-credentials writes by default); throws std::runtime_error when neither applies.
std::string default_security_dir(const std::string& given);

/// Points every service of `spec` at its credentials in `dir`. Throws std::runtime_error naming
/// the service and the missing files when a service has none, and refuses what Fast DDS 2.9.1
/// cannot secure: a discovery server (ROS_DISCOVERY_SERVER, or a `fastdds discovery` service).
void make_secure(LaunchSpec& spec, const std::string& dir);

}  // namespace neuroservo::launch
