# neuroservo-pfc_plan on its spiking networks (regions/planning_snn.hpp): the shipped compact
# subnetworks, rebuilt by scripts/train-models pfc_plan ("{subnet}" is replaced by attraction,
# intrusion and saturation: one model each). The other keys are the rules kept around the
# networks (blind policy, stall retreat, boundary attraction; docs/snn.md). Use it in a launch
# file instead of the teacher's file, or as `neuroservo eval`'s --pfc-plan config.
backend: snn
model: ../../../models/pfc_plan_compact_{subnet}.nsm
calibration: ../calibration.yaml
gains: ../../../config/control/gains.yaml
deadline_s: 0.5           # then plan without prediction (health says so)
saturation: priority      # the only one the snn backend takes (its parts are bounded to tau_max)
blind_policy: observed    # an object a camera does not see moves only where the other sees it
hidden_partner: hold      # while the other object is seen by no camera and near, no attraction (planning.hpp)
hidden_partner_band_um: 600   # near: within s_T + this
boundary_attraction: tangential   # near the other object, no attraction toward it (planning.hpp)
