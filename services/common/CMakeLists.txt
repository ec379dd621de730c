# services/common: the shell every service process shares (options, config, logging, node, health).
neuroservo_library(service SOURCES src/service.cpp
  DEPS neuroservo::msgs neuroservo::dds neuroservo::io CLI11::CLI11 spdlog::spdlog)
