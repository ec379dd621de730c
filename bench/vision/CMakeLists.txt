# Accuracy of neuroservo::vision on seeded random scenes of the simulated rig (a CLI, not a ctest).
add_executable(bench_vision_accuracy bench_vision_accuracy.cpp)
target_link_libraries(bench_vision_accuracy PRIVATE neuroservo::vision neuroservo::sim CLI11::CLI11)
