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

# The independent reader (Foxglove's npm packages, tests/recording/independent): installed into the
# build tree by the RecordingNpm.Install fixture; its cases skip when no npm registry is reachable.
# Label `npm`: leave them out with `ctest -LE npm`.
set(NPM_READER_DIR ${CMAKE_CURRENT_BINARY_DIR}/independent)
add_executable(test_recording_npm test_independent.cpp)
target_link_libraries(test_recording_npm PRIVATE neuroservo::mcap neuroservo::msgs neuroservo::loop
                      nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main GTest::gmock)
target_compile_definitions(test_recording_npm PRIVATE
  NEUROSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NEUROSERVO_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(test_recording_npm neuroservo)
add_test(NAME RecordingNpm.Install
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/independent/install.sh ${NPM_READER_DIR})
set_tests_properties(RecordingNpm.Install PROPERTIES FIXTURES_SETUP npm_reader
                     LABELS "integration;npm" TIMEOUT 600)
# One ctest per case (gtest_discover_tests would not carry the fixture).
foreach(case DecodesEveryMessageOfEveryChannelForEveryCompression
             ReadsAKilledRecordingUpToItsLastCompleteChunk
             ReadsAChannelWithoutASchemaBesideTheDecodedOnes)
  add_test(NAME RecordingNpm.${case} COMMAND test_recording_npm --gtest_filter=RecordingNpm.${case})
  set_tests_properties(RecordingNpm.${case} PROPERTIES LABELS "integration;npm" TIMEOUT 300
                       FIXTURES_REQUIRED npm_reader SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endforeach()
