# Tests of neuroservo::vision against the simulated rig's ground truth (sim linked in tests only).
neuroservo_test(test_vision
  SOURCES test_vision.cpp
  DEPS neuroservo::vision neuroservo::sim)
