# The manipulator gateway: rules in a library (unit-tested), a thin service around them.
neuroservo_library(gateway SOURCES src/gateway.cpp src/config.cpp
  DEPS Eigen3::Eigen neuroservo::control neuroservo::io)
add_executable(neuroservo-gateway src/main.cpp)
target_link_libraries(neuroservo-gateway PRIVATE neuroservo::gateway neuroservo::service)
