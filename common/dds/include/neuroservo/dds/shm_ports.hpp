#pragma once
/// What NeuroServo knows of Fast DDS 2.9.1's shared-memory port files (/dev/shm/fastrtps_port<P>);
/// their removal is remove_shm_ports in node.hpp.

namespace neuroservo::dds {

/// The lowest RTPS participant id of `domain` whose two unicast ports (7410 + 250·domain + 2·id,
/// and + 1 for user traffic) have no shared-memory segment in /dev/shm, neither a live
/// participant's nor one a killed participant left; -1 if every id's has. A Node with shared
/// memory takes this id, because Fast DDS 2.9.1 would take the first port no live process holds:
/// after a SIGKILL that is the dead one's, whose segment the new owner recreates while the other
/// processes keep pushing into the old one they have mapped, unless their watchdog saw the dead
/// listener blocked, which it does not when the listener died while processing a message. Seen: a
/// restarted pfc_plan that received no user data at all, about 1 run in 3 under load, with the
/// gateway, v1 and rig mapping "fastrtps_port57433 (deleted)" (docs/faults.md). The cost: ids left
/// by killed processes stay taken until remove_shm_ports (or a reboot). The hole: `fastdds shm
/// clean` removes a port whose _el lock is free, a killed participant's too, so run it only when
/// no process of the domain is left, or a restarted one may take that id again.
int first_clean_participant_id(int domain);

}  // namespace neuroservo::dds
