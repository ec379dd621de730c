# V1 (regions::VisualCortexTeacher) along real teacher trajectories of seeded scenarios (a CLI,
# not a ctest): invalid views, blind runs, gross errors and a/b swaps per episode; optionally the
# closed loop with V1 in it.
add_executable(bench_vision_track bench_vision_track.cpp)
target_link_libraries(bench_vision_track PRIVATE neuroservo::evaluation neuroservo::regions neuroservo::sim
                      neuroservo::control neuroservo::gateway neuroservo::loop opencv_imgcodecs
                      CLI11::CLI11)
