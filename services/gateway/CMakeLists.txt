# The manipulator gateway service: a thin shell around common/gateway's rules.
add_executable(neuroservo-gateway src/main.cpp)
target_link_libraries(neuroservo-gateway PRIVATE neuroservo::gateway neuroservo::service)
