# neuroservo::control — the classical teacher controllers of SPEC §3 (repulsion, attraction,
# predictive repulsion, saturation, baseline) and their gain tuning. Plain C++ on Eigen.
neuroservo_library(control
  SOURCES src/saturation.cpp
  DEPS Eigen3::Eigen)
