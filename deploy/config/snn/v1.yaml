# neuroservo-v1 on its spiking networks (regions/visual_cortex_snn.hpp): the shipped compact
# models, trained on the rig's 612 x 513 px frames (downscale 4, deploy/config/rig.yaml) and
# refused at start for a calibration of another scale. The global stage (model) sees the whole
# frame pair binned 4 x 4; the foveal stages (regions/visual_cortex_fovea.hpp) then refine each
# end face through crops around the last estimate: the wide one (fovea_wide_model, 192 px binned
# 2 x 2) once, the fine one (fovea_model, 96 px at full resolution) fovea_passes times; the axis
# stage (axis_model) then finds two points of each view's body (axis_near_radii and
# axis_far_radii behind that end face) and alpha becomes the angle through them.
# Rebuilt by scripts/train-models v1 v1_fovea v1_axis. Use it with
# `neuroservo eval avoidance --perception vision --v1 deploy/config/snn/v1.yaml`, or in a launch
# file instead of the teacher's file.
backend: snn
calibration: ../calibration.yaml
model: ../../../models/v1_compact.nsm
fovea_wide_model: ../../../models/v1_fovea_wide_compact.nsm
fovea_model: ../../../models/v1_fovea_compact.nsm
fovea_passes: 2
axis_model: ../../../models/v1_axis_compact.nsm
# After the networks, the tracking rule (regions/view_tracker.hpp, docs/snn.md "V1's tracking
# rule"): a view whose height disagrees with its other view by more than view_agreement_px, or
# that jumps from its track beyond gate_px (+ gate_growth_px a step unseen), is published invalid
# at its track's estimate.
track: true
view_agreement_px: 4
