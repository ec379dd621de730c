# neuroservo-v1 on its spiking network (regions/visual_cortex_snn.hpp): the shipped compact model,
# trained on the rig's 612 x 513 px frames (downscale 4, deploy/config/rig.yaml) and refused at
# start for a calibration of another scale. Rebuilt by scripts/train-models v1. Use it with
# `neuroservo eval avoidance --perception vision --v1 deploy/config/snn/v1.yaml`, or in a launch
# file instead of the teacher's file.
backend: snn
calibration: ../calibration.yaml
model: ../../../models/v1_compact.nsm
