# The `neuroservo` CLI: main.cpp plus one cmd_<name>.cpp per sub-command (self-registering).
file(GLOB NEUROSERVO_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(neuroservo main.cpp launcher.cpp launch_hosts.cpp launch_check.cpp launch_secure.cpp eval_perception_v1.cpp
               eval_perception_vh.cpp ${NEUROSERVO_CLI_COMMANDS})
target_include_directories(neuroservo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(neuroservo PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(neuroservo PRIVATE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
# `dataset` deflates v1's frame chunks itself, on its worker threads (cmd_dataset.cpp).
find_package(ZLIB REQUIRED)
target_link_libraries(neuroservo PRIVATE ZLIB::ZLIB)
target_link_libraries(neuroservo PRIVATE neuroservo::io CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
                      Threads::Threads)
# Libraries the sub-commands use are linked where they exist, so a partial tree still builds.
foreach(lib task io dds mcap msgs msgs_convert msgs_schemas service geometry control vision regions gateway loop sim snn
    evaluation)
  if(TARGET neuroservo_${lib})
    target_link_libraries(neuroservo PRIVATE neuroservo::${lib})
  endif()
endforeach()
