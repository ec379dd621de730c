neuroservo_test(test_io SOURCES test_config.cpp DEPS neuroservo::io)
