# neuroservo-vh on its spiking network (regions/high_visual_cortex_snn.hpp): the shipped compact
# model, rebuilt by scripts/train-models vh. The model records the calibration it was trained
# with (the simulator's exact one); this file's calibration is checked against it at start (1 %).
# Use it with `neuroservo eval avoidance --vh deploy/config/snn/vh.yaml`, or in a launch file
# instead of the teacher's file.
backend: snn
calibration: ../calibration.yaml
model: ../../../models/vh_compact.nsm
