neuroservo_test(test_launch SOURCES test_launch.cpp)
add_dependencies(test_launch neuroservo)
