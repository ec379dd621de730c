# Several hosts on one machine (issue 14): the loop over network namespaces (scripts/hosts), root
# only; label hosts-slow (one label: gtest_discover_tests splits a list; `-LE slow` and `-L hosts`
# are regular expressions, so it is out of the quick suite and selected by -L hosts).
if(TARGET neuroservo-rig AND TARGET neuroservo-v1)
  neuroservo_test(test_hosts SOURCES test_hosts.cpp DEPS nlohmann_json::nlohmann_json
                  LABELS hosts-slow TIMEOUT 300)
  add_dependencies(test_hosts neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1
                   neuroservo-vh neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan
                   neuroservo-cerebellum neuroservo-episode-monitor)
endif()
