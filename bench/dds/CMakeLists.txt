# Inter-process transport benchmarks (bench/dds/run.sh runs them and prints the table).
add_executable(bench_dds bench_dds.cpp)
target_link_libraries(bench_dds PRIVATE neuroservo::msgs neuroservo::dds neuroservo::io CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads)
