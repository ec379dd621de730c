# PFC planning service (teacher backend: eqs. 16-19 through neuroservo::regions), and the episode
# monitor that ends a closed-loop launch (deploy/local.yaml) and prints its summary.
if(TARGET neuroservo_regions)
  add_executable(neuroservo-pfc_plan src/main.cpp)
  target_link_libraries(neuroservo-pfc_plan PRIVATE neuroservo::regions neuroservo::service)
endif()
add_executable(neuroservo-episode-monitor src/episode_monitor.cpp)
target_link_libraries(neuroservo-episode-monitor PRIVATE neuroservo::service
                      nlohmann_json::nlohmann_json Eigen3::Eigen)
