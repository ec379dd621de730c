# neuroservo::regions — the brain regions as plain C++ (no DDS): one interface per region with its
# ports (interfaces.hpp), their backends (backends.hpp: the classical teachers of SPEC §3 today),
# the config readers their services and the in-process loops share, and the calibration. The
# services in services/<region> are thin shells around these.
neuroservo_library(regions
  SOURCES src/calibration.cpp src/view_tracker.cpp src/visual_cortex.cpp src/high_visual_cortex.cpp
          src/prediction.cpp src/planning.cpp src/cerebellum.cpp src/service_config.cpp
          src/interfaces.cpp src/backends.cpp src/shadow.cpp src/cerebellum_snn.cpp src/prediction_snn.cpp
          src/summary_snn.cpp src/visual_cortex_snn.cpp src/visual_cortex_fovea.cpp src/planning_snn.cpp
          src/high_visual_cortex_snn.cpp src/spikes.cpp
  DEPS Eigen3::Eigen neuroservo::task neuroservo::control neuroservo::geometry neuroservo::vision neuroservo::io neuroservo::snn
  PRIVATE_DEPS yaml-cpp)
