# neuroservo::sim — the simulated rig: cameras, manipulator axes, ground truth, renderer, scenario
# sampler. No DDS (the rig service wraps it).
neuroservo_library(sim
  SOURCES
    src/camera.cpp
    src/config.cpp
    src/render.cpp
    src/rig.cpp
    src/scenario.cpp
  DEPS Eigen3::Eigen opencv_core opencv_imgproc yaml-cpp)
# geometry::Cylinder is used header-only until the geometry library links here.
target_include_directories(neuroservo_sim PUBLIC ${PROJECT_SOURCE_DIR}/common/geometry/include)
