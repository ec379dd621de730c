neuroservo_test(test_launch SOURCES test_launch.cpp)
add_dependencies(test_launch neuroservo)
# Placement (--host, --hosts netns errors) and the deploy/hosts/ files; quick, no namespaces.
neuroservo_test(test_launch_hosts SOURCES test_launch_hosts.cpp)
add_dependencies(test_launch_hosts neuroservo)
