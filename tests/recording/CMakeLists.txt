# `neuroservo record`, `replay` and `info` as processes (loopback, own DDS domains: base 170).
neuroservo_test(test_recording SOURCES test_record.cpp
                DEPS neuroservo::mcap neuroservo::msgs neuroservo::msgs_schemas neuroservo::loop
                LABELS integration TIMEOUT 180)
add_dependencies(test_recording neuroservo)
