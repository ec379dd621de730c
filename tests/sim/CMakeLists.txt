neuroservo_test(test_sim
  SOURCES test_camera.cpp test_config.cpp test_render.cpp test_rig.cpp test_scenario.cpp
  DEPS neuroservo::sim yaml-cpp)
