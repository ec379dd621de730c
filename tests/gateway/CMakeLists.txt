neuroservo_test(test_gateway SOURCES test_gateway.cpp test_gateway_config.cpp DEPS neuroservo::gateway)
