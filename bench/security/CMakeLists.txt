# The secure loop's step time against the plain one (docs/security.md).
add_executable(bench_secure_loop bench_secure_loop.cpp)
target_link_libraries(bench_secure_loop PRIVATE neuroservo::msgs neuroservo::dds neuroservo::loop
                      CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(bench_secure_loop PRIVATE NEUROSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
