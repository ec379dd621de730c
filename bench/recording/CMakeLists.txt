# Recording measurements (issue 12, "Measure"): bench/recording/run.sh drives neuroservo record /
# replay / info against bench_record, the rendered-frames publisher.
add_executable(bench_record bench_record.cpp)
target_link_libraries(bench_record PRIVATE neuroservo::msgs neuroservo::dds neuroservo::loop
                      neuroservo::sim CLI11::CLI11 nlohmann_json::nlohmann_json)
