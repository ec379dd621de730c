# Unit tests of neuroservo::regions (the teachers), against the simulated rig in-process.
if(TARGET neuroservo_regions)
  neuroservo_test(test_regions
    SOURCES test_regions.cpp
    DEPS neuroservo::regions neuroservo::sim yaml-cpp)
endif()
