# neuroservo::control — the classical teacher controllers of SPEC §3 (repulsion, attraction,
# predictive repulsion, saturation, baseline) and their gain tuning. Plain C++ on Eigen.
neuroservo_library(control
  SOURCES src/saturation.cpp src/drive.cpp src/repulsion.cpp src/attraction.cpp
          src/predictive.cpp src/baseline.cpp src/gains.cpp src/gains_update.cpp
          src/tuning.cpp
  DEPS Eigen3::Eigen neuroservo::io neuroservo::task
  PRIVATE_DEPS yaml-cpp)
