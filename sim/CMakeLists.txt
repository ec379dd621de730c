# neuroservo::sim — the simulated rig: cameras, manipulator axes, ground truth, renderer, scenario
# sampler. No DDS (the rig service wraps it).
neuroservo_library(sim
  SOURCES
    src/camera.cpp
    src/config.cpp
    src/render.cpp
    src/rig.cpp
    src/scenario.cpp
    src/truth_distance.cpp
  DEPS Eigen3::Eigen opencv_core opencv_imgproc neuroservo::io neuroservo::geometry)
