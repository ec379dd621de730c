# `neuroservo dataset`: runs the built CLI on tiny sets and reads them back with H5Cpp.
if(TARGET neuroservo AND TARGET neuroservo_regions AND TARGET neuroservo_sim)
  neuroservo_test(test_dataset
    SOURCES test_dataset.cpp
    DEPS neuroservo::regions neuroservo::control neuroservo::geometry neuroservo::sim yaml-cpp
         ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
  target_include_directories(test_dataset PRIVATE ${HDF5_INCLUDE_DIRS})
  add_dependencies(test_dataset neuroservo)
endif()
