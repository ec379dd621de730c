# neuroservo_library(<name> SOURCES ... DEPS ...)
#   A library under common/<name> or sim/: target neuroservo_<name>, alias neuroservo::<name>,
#   public headers in include/ (included as <neuroservo/<name>/...>).
function(neuroservo_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(neuroservo_${name} STATIC ${ARG_SOURCES})
  add_library(neuroservo::${name} ALIAS neuroservo_${name})
  target_include_directories(neuroservo_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(neuroservo_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(neuroservo_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# neuroservo_test(<name> SOURCES ... DEPS ... [LABELS unit|integration|slow ...])
#   A GoogleTest executable; every test case becomes a ctest test with the given labels
#   (default: unit). CI runs everything but the label `slow`.
function(neuroservo_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # Sanitizer builds run several times slower (the tsan preset sets 4): the limits scale, the
  # tests do not change.
  if(NEUROSERVO_TEST_TIMEOUT_SCALE GREATER 1)
    math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${NEUROSERVO_TEST_TIMEOUT_SCALE}")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    NEUROSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NEUROSERVO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()
