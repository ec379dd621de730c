# The simulated rig service (sim/ wrapped in DDS).
if(TARGET neuroservo_sim)
  add_executable(neuroservo-rig src/main.cpp)
  target_include_directories(neuroservo-rig PRIVATE src)
  target_link_libraries(neuroservo-rig PRIVATE neuroservo::sim neuroservo::service)
endif()
