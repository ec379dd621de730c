# neuroservo::loop — the closed loop declared once (declaration.hpp: topics, nodes, the topic of
# every port), for every runner (the services, launch --check, the in-process loop of
# evaluation/), and the episode rules (episode_rules.hpp).
neuroservo_library(loop SOURCES src/declaration.cpp src/episode_rules.cpp
  DEPS Eigen3::Eigen neuroservo::task neuroservo::regions neuroservo::io PRIVATE_DEPS yaml-cpp)
