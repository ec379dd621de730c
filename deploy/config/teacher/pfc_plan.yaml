backend: teacher
calibration: ../calibration.yaml
gains: ../../../config/control/gains.yaml
deadline_s: 0.5           # then plan without prediction (health says so)
saturation: priority      # eq. 19: the predictive repulsion keeps its share (regions/planning.hpp)
blind_policy: observed    # an object a camera does not see moves only where the other sees it
hidden_partner: hold      # while the other object is seen by no camera and near, no attraction (planning.hpp)
hidden_partner_band_um: 600   # near: within s_T + this
boundary_attraction: tangential   # near the other object, no attraction toward it (planning.hpp)
