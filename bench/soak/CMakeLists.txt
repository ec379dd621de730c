# The soak (issue 13, docs/faults.md "Soak"), by hand: `ctest -L soak-slow` runs bench/soak/run.sh
# (the real-time teacher loop of deploy/soak.yaml for SOAK_S seconds, default 3600, on DDS domain
# SOAK_DOMAIN, default 5) and fails when a sampled figure grew or the launch left a process or a
# /dev/shm entry behind. Its figures: build/soak/summary.md.
add_test(NAME Soak.RealtimeLoopNothingGrowsNothingLeft
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_BINARY_DIR} -- --out ${CMAKE_BINARY_DIR}/soak)
set_tests_properties(Soak.RealtimeLoopNothingGrowsNothingLeft PROPERTIES
                     LABELS soak-slow TIMEOUT 4200 RUN_SERIAL TRUE)
