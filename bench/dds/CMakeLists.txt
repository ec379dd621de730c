# Inter-process transport benchmarks (bench/dds/run.sh runs them and prints the table).
add_executable(bench_dds bench_dds.cpp)
target_link_libraries(bench_dds PRIVATE neuroservo::msgs neuroservo::dds CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(bench_dds PRIVATE NEUROSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
