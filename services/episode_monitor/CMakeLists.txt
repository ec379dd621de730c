# The episode monitor: ends a closed-loop launch (deploy/local.yaml) and prints its summary, scored
# with the rules `neuroservo eval` uses (neuroservo::evaluation's episode_rules.hpp). An
# evaluation tool: it reads the rig's truth, which no brain region may.
if(TARGET neuroservo_evaluation)
  add_executable(neuroservo-episode-monitor src/main.cpp)
  target_link_libraries(neuroservo-episode-monitor PRIVATE neuroservo::evaluation neuroservo::service
                        nlohmann_json::nlohmann_json Eigen3::Eigen)
endif()
