#pragma once
/// @file launch_hosts.hpp
/// Placement of a launch file's services on hosts (issue 14). Each service may name a `host`
/// (all of them or none: a file half placed is refused). Then one file serves every machine:
///  - `neuroservo launch FILE --host h1` starts only h1's services (run it on each machine with its
///    own name). The launch's end follows that host's services: it ends when its main service exits
///    if it has one, when a required service dies, or when stopped (Ctrl-C/SIGTERM); a host without
///    a main service (the rig's, say) runs until it is stopped, since the episode's end is seen on
///    another machine.
///  - `neuroservo launch FILE --hosts netns` starts every host's services on this machine, each in
///    the network namespace <netns_prefix><host> (`ip netns exec`; namespaces from `scripts/hosts
///    up N`, named <prefix>h1 .. hN). One launcher holds them all, so the main service ends the
///    whole launch as on one host.
#include <string>

#include "launcher.hpp"

namespace neuroservo::launch {

struct Placement {
  std::string host;          ///< --host: only this host's services; empty: all
  bool netns = false;        ///< --hosts netns
  std::string netns_prefix = "neuroservo-";
};

/// The hosts the file names, in first-use order (empty when it places nothing).
std::vector<std::string> hosts_of(const LaunchSpec& spec);

/// Applies `p` to `spec` (services dropped or wrapped in `ip netns exec`); `self_dir` is where bare
/// exec names are looked for first, as the launcher does. Throws std::invalid_argument with a clear
/// message: unknown host (the known ones listed), a file that places only some services, --host or
/// --hosts without placement, a missing namespace (the scripts/hosts command that makes it), no
/// `ip`, or not root. Returns notes to print (e.g. that the host has no main service).
std::vector<std::string> apply_placement(LaunchSpec& spec, const Placement& p,
                                         const std::string& self_dir);

}  // namespace neuroservo::launch
