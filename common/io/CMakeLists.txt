# common/io: configuration (strict YAML), logging, process signals.
neuroservo_library(io SOURCES src/config.cpp src/runtime.cpp DEPS yaml-cpp spdlog::spdlog)
