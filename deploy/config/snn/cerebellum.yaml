# neuroservo-cerebellum on its spiking network (regions/cerebellum_snn.hpp): the shipped compact
# model, rebuilt by scripts/train-models. Use it with `neuroservo eval avoidance --cerebellum
# deploy/config/snn/cerebellum.yaml`, or in a launch file instead of the teacher's file.
backend: snn
model: ../../../models/cerebellum_compact.nsm
