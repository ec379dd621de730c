# neuroservo::control — the classical teacher controllers of SPEC §3 (repulsion, attraction,
# predictive repulsion, saturation, baseline) and their gain tuning. Plain C++ on Eigen.
neuroservo_library(control
  SOURCES src/saturation.cpp src/drive.cpp src/repulsion.cpp src/attraction.cpp
          src/predictive.cpp src/planner.cpp src/baseline.cpp src/gains.cpp src/tuning.cpp
  DEPS Eigen3::Eigen neuroservo::io
  PRIVATE_DEPS yaml-cpp)
# The axis model is header-only; use its include path without linking neuroservo::sim.
target_include_directories(neuroservo_control PUBLIC ${PROJECT_SOURCE_DIR}/sim/include)

# Tuning tool: writes config/control/gains.yaml (see tuning.hpp).
add_executable(neuroservo_control_tune src/tune_main.cpp)
target_link_libraries(neuroservo_control_tune PRIVATE neuroservo::control CLI11::CLI11)
