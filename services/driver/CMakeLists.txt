# Scripted driver (bring-up, demo, tests): stands in for the planner.
add_executable(neuroservo-driver src/main.cpp)
target_link_libraries(neuroservo-driver PRIVATE neuroservo::service nlohmann_json::nlohmann_json
                      Eigen3::Eigen)
