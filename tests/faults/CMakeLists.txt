# Faults in the multi-process teacher loop (issue 13): `neuroservo eval faults` cases as tests.
# test_faults: a quick subset (integration; DDS domains 200..203); test_fault_matrix: every
# (service, fault) of the matrix (slow, by hand; domain 210).
if(TARGET neuroservo-rig AND TARGET neuroservo-v1)
  set(_fault_services neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1 neuroservo-vh
      neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan neuroservo-cerebellum
      neuroservo-episode-monitor)
  neuroservo_test(test_faults SOURCES test_faults.cpp
                  DEPS neuroservo::sim nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
  add_dependencies(test_faults ${_fault_services})
  neuroservo_test(test_fault_matrix SOURCES test_fault_matrix.cpp
                  DEPS nlohmann_json::nlohmann_json LABELS slow TIMEOUT 3600)
  add_dependencies(test_fault_matrix ${_fault_services})
endif()
