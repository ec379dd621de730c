# PFC planning service (teacher backend: eqs. 16-19 through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-pfc_plan src/main.cpp)
  target_link_libraries(neuroservo-pfc_plan PRIVATE neuroservo::regions neuroservo::service)
endif()
