# DDS Security (docs/security.md): credentials from deploy/security/make-credentials (openssl),
# the secure loop over loopback, and the attacks it must stop; each case its own DDS domain
# (suite base 40). Label `security` (one label: gtest_discover_tests splits a list of them); a few
# seconds a case, the secure loop about as long as the teacher loop's (label integration).
if(TARGET neuroservo-rig AND TARGET neuroservo-gateway)
  neuroservo_test(test_security SOURCES test_security.cpp
                  DEPS neuroservo::dds neuroservo::msgs neuroservo::msgs_convert neuroservo::loop
                       nlohmann_json::nlohmann_json
                  LABELS security TIMEOUT 300)
  # The secure loop alone, out of the quick suite (its start can stall under load: docs/security.md).
  neuroservo_test(test_security_loop SOURCES test_security.cpp
                  DEPS neuroservo::dds neuroservo::msgs neuroservo::msgs_convert neuroservo::loop
                       nlohmann_json::nlohmann_json
                  LABELS security-slow TIMEOUT 300)
  target_compile_definitions(test_security_loop PRIVATE NEUROSERVO_SECURITY_LOOP=1)
  foreach(t test_security test_security_loop)
  add_dependencies(${t} neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1
                   neuroservo-vh neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan
                   neuroservo-cerebellum neuroservo-episode-monitor)
  endforeach()
endif()
