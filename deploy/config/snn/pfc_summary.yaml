# neuroservo-pfc_summary on its spiking network (regions/summary_snn.hpp): the shipped compact
# summary, rebuilt by scripts/train-models pfc_summary on the outputs of the shipped members
# models/pfc_predict_compact_m{0,1,2}.nsm (its provenance names them). One member slot a member:
# a lost or late member leaves its slot silent. Use it in a launch file instead of the teacher's
# file, or as `neuroservo eval`'s --pfc-summary config (with deploy/config/snn/pfc_predict.yaml).
backend: snn
members: 3
horizon: 3
deadline_s: 0.2           # below pfc_plan's deadline_s
model: ../../../models/pfc_summary_compact.nsm
