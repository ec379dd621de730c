if(TARGET neuroservo-rig)
  neuroservo_test(test_service_cli SOURCES test_service_cli.cpp)
  add_dependencies(test_service_cli neuroservo-rig neuroservo-gateway neuroservo-driver)
endif()
