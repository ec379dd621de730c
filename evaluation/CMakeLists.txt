# neuroservo::evaluation — above sim/ (it runs the simulated rig): the teacher loop in one process (closed_loop.hpp) and the avoidance
# evaluation's summaries and traces (report.hpp), behind `neuroservo eval`.
neuroservo_library(evaluation
  SOURCES src/closed_loop.cpp src/report.cpp src/config.cpp src/exact_calibration.cpp src/cerebellum_reaction.cpp src/cerebellum_ppo.cpp
  DEPS Eigen3::Eigen neuroservo::regions neuroservo::sim neuroservo::control neuroservo::gateway
       neuroservo::loop neuroservo::io
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
