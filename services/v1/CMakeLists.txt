# Primary visual cortex service (teacher backend: common/vision through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-v1 src/main.cpp)
  target_link_libraries(neuroservo-v1 PRIVATE neuroservo::regions neuroservo::service)
endif()
