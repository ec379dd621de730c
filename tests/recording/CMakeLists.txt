# `neuroservo record`, `replay` and `info` as processes (loopback, own DDS domains: bases 170, 180).
neuroservo_test(test_recording SOURCES test_record.cpp test_replay.cpp
                DEPS neuroservo::mcap neuroservo::msgs neuroservo::msgs_schemas neuroservo::loop
                LABELS integration TIMEOUT 300)
add_dependencies(test_recording neuroservo)
foreach(exe neuroservo-rig neuroservo-gateway neuroservo-driver neuroservo-v1 neuroservo-vh)
  if(TARGET ${exe})
    add_dependencies(test_recording ${exe})
  endif()
endforeach()
