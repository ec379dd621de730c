# neuroservo::sim — the simulated rig: cameras, manipulator axes, ground truth, renderer, scenario
# sampler, the rig service's config file (rig_service.hpp) and its real-time command intake
# (realtime_commands.hpp: the staleness bound). No DDS (the rig service wraps it).
neuroservo_library(sim
  SOURCES
    src/camera.cpp
    src/config.cpp
    src/render.cpp
    src/rig.cpp
    src/scenario.cpp
    src/truth_distance.cpp
    src/rig_service.cpp
    src/realtime_commands.cpp
  DEPS Eigen3::Eigen opencv_core opencv_imgproc yaml-cpp neuroservo::geometry neuroservo::control neuroservo::io neuroservo::task)
