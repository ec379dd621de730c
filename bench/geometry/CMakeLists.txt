# bench_geometry: certified Ceres distance beside FCL (same pairs) and the projection oracle.
add_executable(bench_geometry bench_geometry.cpp)
target_include_directories(bench_geometry PRIVATE ${PROJECT_SOURCE_DIR}/tests/geometry)
target_link_libraries(bench_geometry PRIVATE neuroservo::geometry benchmark::benchmark)
if(TARGET PkgConfig::FCL)
  target_link_libraries(bench_geometry PRIVATE PkgConfig::FCL)
  target_compile_definitions(bench_geometry PRIVATE NEUROSERVO_HAVE_FCL)
endif()
