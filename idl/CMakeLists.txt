# Message types: fastddsgen runs at build time into the build tree (nothing generated is
# committed). `-typeros2` registers the types as neuroservo::msg::dds_::T_ so ROS 2 tools can see
# them (topics carry the rt/ prefix, see common/dds).
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(IDL_FILES Header Rig Brain Control)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/neuroservo/msg)
set(GEN_SOURCES)
set(IDL_PATHS)
foreach(idl ${IDL_FILES})
  list(APPEND IDL_PATHS ${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl)
  list(APPEND GEN_SOURCES ${GEN_DIR}/${idl}.cxx ${GEN_DIR}/${idl}PubSubTypes.cxx)
endforeach()
set(GEN_HEADERS ${GEN_SOURCES})
list(TRANSFORM GEN_HEADERS REPLACE "\\.cxx$" ".h")
add_custom_command(
  OUTPUT ${GEN_SOURCES} ${GEN_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}
  COMMAND ${FASTDDSGEN} -typeros2 -replace -d ${GEN_DIR} -I ${CMAKE_CURRENT_SOURCE_DIR} ${IDL_PATHS}
  DEPENDS ${IDL_PATHS}
  COMMENT "fastddsgen: generating message types"
  VERBATIM)
add_library(neuroservo_msgs STATIC ${GEN_SOURCES})
add_library(neuroservo::msgs ALIAS neuroservo_msgs)
# Generated code is included as <neuroservo/msg/Rig.h>; the generated files include each other
# by bare name, hence the second include directory.
target_include_directories(neuroservo_msgs SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated
                                                         ${GEN_DIR})
target_include_directories(neuroservo_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(neuroservo_msgs PRIVATE -w)
target_link_libraries(neuroservo_msgs PUBLIC fastrtps fastcdr neuroservo::dds)
set_target_properties(neuroservo_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The conversions between messages and the paper's vectors / the regions' values (convert.hpp):
# the one place a message layout is spelled out.
add_library(neuroservo_msgs_convert STATIC src/convert.cpp)
add_library(neuroservo::msgs_convert ALIAS neuroservo_msgs_convert)
target_link_libraries(neuroservo_msgs_convert PUBLIC neuroservo::msgs neuroservo::regions
                      neuroservo::task)
set_target_properties(neuroservo_msgs_convert PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Each message type's MCAP schema (omgidl), generated from the same IDL files at build time
# (omgidl_schemas.cmake): <neuroservo/msgs/schemas.hpp>. DDS-free; `neuroservo record` uses it.
set(SCHEMA_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/omgidl_schemas.cpp)
string(REPLACE ";" "|" IDL_PATH_ARG "${IDL_PATHS}")  # one argument (the script splits it)
add_custom_command(
  OUTPUT ${SCHEMA_CPP}
  COMMAND ${CMAKE_COMMAND} -DIDL_FILES=${IDL_PATH_ARG} -DOUT_CPP=${SCHEMA_CPP}
          -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/generated/omgidl
          -P ${CMAKE_CURRENT_SOURCE_DIR}/omgidl_schemas.cmake
  DEPENDS ${IDL_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/omgidl_schemas.cmake
  COMMENT "omgidl: generating the MCAP schemas of the message types"
  VERBATIM)
add_library(neuroservo_msgs_schemas STATIC ${SCHEMA_CPP})
add_library(neuroservo::msgs_schemas ALIAS neuroservo_msgs_schemas)
target_include_directories(neuroservo_msgs_schemas PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(neuroservo_msgs_schemas PROPERTIES POSITION_INDEPENDENT_CODE ON)
