# Cerebellum service (teacher backend: repulsion, eqs. 13-15, through neuroservo::regions).
if(TARGET neuroservo_regions)
  add_executable(neuroservo-cerebellum src/main.cpp)
  target_link_libraries(neuroservo-cerebellum PRIVATE neuroservo::regions neuroservo::service)
endif()
