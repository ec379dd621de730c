neuroservo_test(test_io SOURCES test_config.cpp test_param.cpp test_home.cpp DEPS neuroservo::io)
