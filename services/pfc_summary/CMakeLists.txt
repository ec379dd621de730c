# PFC prediction summary service (teacher backend through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-pfc_summary src/main.cpp)
  target_link_libraries(neuroservo-pfc_summary PRIVATE neuroservo::regions neuroservo::service)
endif()
