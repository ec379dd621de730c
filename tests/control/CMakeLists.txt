neuroservo_test(test_control_saturation SOURCES test_saturation.cpp DEPS neuroservo::control)
