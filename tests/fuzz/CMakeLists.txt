# Fuzzing (issue 13), see tests/README.md "Fuzzing".
# Regression tests of the fuzzers' findings: every build, label unit.
neuroservo_test(test_fuzz_regressions
  SOURCES test_fuzz_regressions.cpp ${PROJECT_SOURCE_DIR}/tools/neuroservo/launcher.cpp
  DEPS neuroservo::io neuroservo::mcap neuroservo::snn neuroservo::msgs neuroservo::geometry
       nlohmann_json::nlohmann_json)
target_include_directories(test_fuzz_regressions PRIVATE ${PROJECT_SOURCE_DIR}/tools/neuroservo)

# The libFuzzer targets: only in the `fuzz` preset (cmake/NeuroservoFuzz.cmake).
if(NOT NEUROSERVO_FUZZ_SUPPORTED)
  return()
endif()
add_custom_target(fuzz_targets)
set(NEUROSERVO_FUZZ_SMOKE_RUNS 4000 CACHE STRING "Inputs per target in the fuzz-smoke tests")
set(NEUROSERVO_FUZZ_RUNS 1000000 CACHE STRING "Inputs per target in the fuzz tests (by hand)")

# neuroservo_fuzz(<name> SOURCES ... DEPS ... [SMOKE_RUNS n]): executable fuzz_<name>, seed corpus
# tests/fuzz/corpus/<name> (committed, never written), working corpus build/fuzz/corpus/<name>
# (new inputs go there), and two ctest tests: fuzz-smoke.<name> (label fuzz-smoke: the seeds plus
# NEUROSERVO_FUZZ_SMOKE_RUNS inputs, from the seeds alone each time; CI) and fuzz.<name> (label fuzz: NEUROSERVO_FUZZ_RUNS inputs).
function(neuroservo_fuzz name)
  cmake_parse_arguments(ARG "" "SMOKE_RUNS" "SOURCES;DEPS" ${ARGN})
  if(NOT DEFINED ARG_SMOKE_RUNS)
    set(ARG_SMOKE_RUNS ${NEUROSERVO_FUZZ_SMOKE_RUNS})
  endif()
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(fuzz_targets fuzz_${name})
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(work ${PROJECT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${work})
  set(common -seed=1 -timeout=25 -rss_limit_mb=2048 -print_final_stats=1
             -artifact_prefix=${PROJECT_BINARY_DIR}/corpus/${name}-)
  # The smoke pass starts from the seeds alone every time (an empty working folder), so with its
  # fixed -seed it runs the same inputs on every machine.
  set(smoke ${PROJECT_BINARY_DIR}/corpus/${name}-smoke)
  add_test(NAME fuzz-smoke.${name}
           COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && shift && exec \"$@\"" smoke
                   ${smoke} $<TARGET_FILE:fuzz_${name}> ${common}
                   -runs=${ARG_SMOKE_RUNS} ${smoke} ${seeds})
  set_tests_properties(fuzz-smoke.${name} PROPERTIES LABELS fuzz-smoke TIMEOUT 300)
  add_test(NAME fuzz.${name} COMMAND fuzz_${name} ${common} -runs=${NEUROSERVO_FUZZ_RUNS} ${work} ${seeds})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 0)
endfunction()

neuroservo_fuzz(distance SOURCES fuzz_distance.cpp
  DEPS neuroservo::geometry nlohmann_json::nlohmann_json)
target_include_directories(fuzz_distance PRIVATE ${PROJECT_SOURCE_DIR}/tools/neuroservo)
neuroservo_fuzz(config SOURCES fuzz_config.cpp
  DEPS neuroservo::io neuroservo::control neuroservo::regions neuroservo::sim neuroservo::gateway
       neuroservo::loop neuroservo::snn)
find_package(ZLIB REQUIRED)
neuroservo_fuzz(model SOURCES fuzz_model.cpp DEPS neuroservo::snn ZLIB::ZLIB)
neuroservo_fuzz(mcap SOURCES fuzz_mcap.cpp DEPS neuroservo::mcap)
neuroservo_fuzz(cdr SOURCES fuzz_cdr.cpp DEPS neuroservo::msgs)
neuroservo_fuzz(launch SOURCES fuzz_launch.cpp ${PROJECT_SOURCE_DIR}/tools/neuroservo/launcher.cpp
  DEPS neuroservo::io)
target_include_directories(fuzz_launch PRIVATE ${PROJECT_SOURCE_DIR}/tools/neuroservo)
# Smoke over the seeds only: within its first 8 mutations (-seed=1) the fuzzer finds a file on
# which Debian's libhdf5 1.10.8 loops forever reading a variable-length string attribute
# (H5HG_read, the global heap), a library bug h5_read.hpp cannot route around; see
# tests/README.md "Fuzzing". Fuzz it by hand (label fuzz) and expect that hang.
neuroservo_fuzz(h5 SOURCES fuzz_h5.cpp DEPS ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES} SMOKE_RUNS 0)
target_include_directories(fuzz_h5 PRIVATE ${PROJECT_SOURCE_DIR}/tools/neuroservo ${HDF5_INCLUDE_DIRS})
# About 20 ms an input on the shared CI machine: a shorter smoke pass keeps the quick suite quick.
neuroservo_fuzz(frames SOURCES fuzz_frames.cpp DEPS neuroservo::vision SMOKE_RUNS 1000)

# Writes the binary seeds (a tiny model file, tiny MCAP files, CDR payloads) into a folder; run
# once by hand, its output is what tests/fuzz/corpus holds (see tests/README.md).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE neuroservo::snn neuroservo::mcap neuroservo::msgs)
