# The in-process closed loop (evaluation/) and `neuroservo eval avoidance`.
if(TARGET neuroservo_evaluation)
  neuroservo_test(test_evaluation
    SOURCES test_evaluation.cpp test_config_files.cpp
    DEPS neuroservo::evaluation neuroservo::sim neuroservo::gateway neuroservo::loop
         neuroservo::regions nlohmann_json::nlohmann_json
    TIMEOUT 600)
  if(TARGET neuroservo)
    add_dependencies(test_evaluation neuroservo)
  endif()
endif()
