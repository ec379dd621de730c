# services/common: the shell every service process shares (options, config, logging, node, health).
neuroservo_library(service SOURCES src/service.cpp
  DEPS neuroservo::msgs neuroservo::msgs_convert neuroservo::loop neuroservo::dds neuroservo::io CLI11::CLI11 spdlog::spdlog)
