# The simulated rig service: sim/ wrapped in DDS. Its config reader is sim's
# (sim/rig_service.hpp), which the in-process loop reads the same file with.
add_executable(neuroservo-rig src/main.cpp)
target_include_directories(neuroservo-rig PRIVATE src)
target_link_libraries(neuroservo-rig PRIVATE neuroservo::sim neuroservo::loop neuroservo::service)
