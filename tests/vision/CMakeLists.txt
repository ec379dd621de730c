# Tests of neuroservo::vision against the simulated rig's ground truth (sim linked in tests only).
neuroservo_test(test_vision
  SOURCES test_vision.cpp
  DEPS neuroservo::vision neuroservo::sim)
# Each step of the feature pipeline on its own (detail/feature_stages.hpp), on synthetic frames.
neuroservo_test(test_feature_stages
  SOURCES test_feature_stages.cpp
  DEPS neuroservo::vision)
