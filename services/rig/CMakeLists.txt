# The simulated rig service (sim/ wrapped in DDS), and its config reader as a library (the
# in-process loop of common/evaluation reads the same file).
if(TARGET neuroservo_sim)
  neuroservo_library(rig SOURCES src/config.cpp
    DEPS neuroservo::io neuroservo::sim)
  add_executable(neuroservo-rig src/main.cpp)
  target_include_directories(neuroservo-rig PRIVATE src)
  target_link_libraries(neuroservo-rig PRIVATE neuroservo::rig neuroservo::sim neuroservo::service)
endif()
