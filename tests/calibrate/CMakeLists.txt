# `neuroservo calibrate` against the simulated rig (rig, gateway, v1, calibrate as processes over
# loopback, own DDS domain), and its failure modes against a scripted fake v1.
if(TARGET neuroservo AND TARGET neuroservo-rig AND TARGET neuroservo-v1 AND TARGET neuroservo-gateway)
  neuroservo_test(test_calibrate SOURCES test_calibrate.cpp
                  DEPS neuroservo::msgs neuroservo::msgs_convert neuroservo::loop neuroservo::regions Eigen3::Eigen
                  LABELS integration TIMEOUT 120)
  add_dependencies(test_calibrate neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1)
endif()
