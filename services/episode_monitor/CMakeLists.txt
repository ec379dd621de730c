# The episode monitor: ends a closed-loop launch (deploy/local.yaml, teacher.yaml) and prints its
# summary, scored with the rules `neuroservo eval` uses (common/loop's episode_rules.hpp). An
# evaluation tool: it reads the rig's truth, which no brain region may.
add_executable(neuroservo-episode-monitor src/main.cpp)
target_link_libraries(neuroservo-episode-monitor PRIVATE neuroservo::loop neuroservo::service
                      nlohmann_json::nlohmann_json Eigen3::Eigen)
