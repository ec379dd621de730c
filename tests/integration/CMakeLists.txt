# Multi-process tests over loopback (own DDS domain per test process).
if(TARGET neuroservo-rig)
  neuroservo_test(test_integration_rig SOURCES test_rig_gateway.cpp DEPS neuroservo::msgs neuroservo::loop neuroservo::sim
                  LABELS integration TIMEOUT 180)
  add_dependencies(test_integration_rig neuroservo-rig neuroservo-gateway neuroservo-driver)
endif()
