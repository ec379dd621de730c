# neuroservo::regions — the classical teachers of the brain regions (SPEC §3) as plain C++ classes
# (no DDS): v1, vh, pfc_predict members, pfc_summary, pfc_plan, cerebellum, and the calibration
# they share. The services in services/<region> are thin shells around these.
neuroservo_library(regions
  SOURCES src/calibration.cpp src/visual_cortex.cpp src/high_visual_cortex.cpp
          src/prediction.cpp src/planning.cpp src/cerebellum.cpp src/service_config.cpp
  DEPS Eigen3::Eigen neuroservo::control neuroservo::geometry neuroservo::vision neuroservo::io
  PRIVATE_DEPS yaml-cpp)
target_compile_definitions(neuroservo_regions PRIVATE
  NEUROSERVO_REGIONS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
