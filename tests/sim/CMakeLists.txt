neuroservo_test(test_sim
  SOURCES test_camera.cpp test_config.cpp test_render.cpp test_rig.cpp test_scenario.cpp
    test_realtime_commands.cpp
  DEPS neuroservo::sim yaml-cpp)
