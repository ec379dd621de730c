# bench_snn: NeuroServo SNN inference latency and STBP throughput (Google Benchmark), plus
# --export (same networks and data for the peers in bench/peers/) and --stats (per-layer firing
# rates and synaptic operations). bench/snn/run_peers.sh runs every contender in one run.
add_executable(bench_snn bench_snn.cpp)
target_link_libraries(bench_snn PRIVATE neuroservo::snn benchmark::benchmark)
