neuroservo_test(test_gateway SOURCES test_gateway.cpp DEPS neuroservo::gateway)
