# neuroservo::snn — spiking networks: LIF, population coding, layers from a declarative
# description, STBP training, sparse batch-1 inference, model files. See docs/snn.md.
find_package(ZLIB REQUIRED)
neuroservo_library(snn
  SOURCES src/coding.cpp src/description.cpp src/network.cpp src/trainer.cpp src/fit.cpp src/model_file.cpp src/ppo.cpp src/checkpoint_file.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads neuroservo::io
  PRIVATE_DEPS yaml-cpp ZLIB::ZLIB)
# Opt-in: compile the engine and everything that links it with -march=native (AVX2/FMA GEMMs).
# Off by default: Eigen objects must be built with the same vector flags on both sides of a call.
option(NEUROSERVO_SNN_NATIVE "Build neuroservo::snn (PUBLIC) with -march=native" OFF)
if(NEUROSERVO_SNN_NATIVE)
  target_compile_options(neuroservo_snn PUBLIC -march=native)
endif()
