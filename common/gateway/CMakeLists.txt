# neuroservo::gateway — the manipulator gateway's rules (sum, per-axis clamp, norm saturation, NaN
# guard, deadline safe stop), DDS-free like every region, so the service (services/gateway) and
# every in-process loop apply the same rules.
neuroservo_library(gateway SOURCES src/gateway.cpp src/config.cpp
  DEPS Eigen3::Eigen neuroservo::task neuroservo::control neuroservo::io PRIVATE_DEPS yaml-cpp)
