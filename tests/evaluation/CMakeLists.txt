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

# PPO fine-tuning of the cerebellum (evaluation/cerebellum_ppo.hpp): tiny actors, few episodes.
if(TARGET neuroservo_evaluation)
  neuroservo_test(test_cerebellum_ppo SOURCES test_cerebellum_ppo.cpp
    DEPS neuroservo::evaluation neuroservo::regions neuroservo::snn TIMEOUT 300)
endif()

# `neuroservo eval report`: the page from the steps' files (quick), the whole pipeline (slow).
if(TARGET neuroservo)
  neuroservo_test(test_eval_report SOURCES test_eval_report.cpp TIMEOUT 120)
  add_dependencies(test_eval_report neuroservo)
  neuroservo_test(test_eval_report_run SOURCES test_eval_report_run.cpp LABELS slow TIMEOUT 1200)
  add_dependencies(test_eval_report_run neuroservo)
endif()
