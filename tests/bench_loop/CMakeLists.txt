# `neuroservo bench loop` (issue 11, deliverable 5): a few real-time steps of the multi-process
# loop on its own DDS domain (base 130; bench/dds draws from 200-229); the summary's shape, never its timings.
if(TARGET neuroservo-rig AND TARGET neuroservo-v1)
  neuroservo_test(test_bench_loop SOURCES test_bench_loop.cpp
                  DEPS neuroservo::loop nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
  add_dependencies(test_bench_loop neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1
                   neuroservo-vh neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan
                   neuroservo-cerebellum)
endif()
