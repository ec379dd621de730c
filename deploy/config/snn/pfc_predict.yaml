# neuroservo-pfc_predict on its spiking network (regions/prediction_snn.hpp): the shipped compact
# members, rebuilt by scripts/train-models (one model a member: --member N picks
# pfc_predict_compact_mN.nsm). Use it in a launch file instead of the teacher's file, or as
# `neuroservo eval`'s pfc_predict config.
backend: snn
horizon: 3
model: ../../../models/pfc_predict_compact_m{member}.nsm
