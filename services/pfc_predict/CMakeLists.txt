# PFC prediction ensemble member service (teacher backend through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-pfc_predict src/main.cpp)
  target_link_libraries(neuroservo-pfc_predict PRIVATE neuroservo::regions neuroservo::service)
endif()
