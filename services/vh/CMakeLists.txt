# High-level visual cortex service (teacher backend: eqs. 9-11 through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-vh src/main.cpp)
  target_link_libraries(neuroservo-vh PRIVATE neuroservo::regions neuroservo::service)
endif()
