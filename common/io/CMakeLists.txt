# common/io: configuration (strict YAML, parameter declarations), logging, process signals.
neuroservo_library(io SOURCES src/config.cpp src/param.cpp src/runtime.cpp
                   DEPS yaml-cpp spdlog::spdlog Eigen3::Eigen)
