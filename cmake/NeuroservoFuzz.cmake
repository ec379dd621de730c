# NEUROSERVO_FUZZ (the `fuzz` preset): libFuzzer targets under tests/fuzz. Every library is
# compiled with -fsanitize=fuzzer-no-link,address,undefined (coverage for the fuzzer, the
# sanitizers' checks); the targets link -fsanitize=fuzzer. Only a compiler that links a libFuzzer
# program gets this (clang-14 with libfuzzer-14-dev); any other leaves the build as it is.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer")
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]] NEUROSERVO_FUZZ_SUPPORTED)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT NEUROSERVO_FUZZ_SUPPORTED)
  message(WARNING "NEUROSERVO_FUZZ: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer "
                  "(use clang-14 and libfuzzer-14-dev: the `fuzz` preset); no fuzz targets")
  return()
endif()
# Errors stop the run (a finding); frame pointers for readable stacks. The preset builds -O1
# -gline-tables-only with assertions on (they are findings too).
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)
