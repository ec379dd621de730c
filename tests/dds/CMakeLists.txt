neuroservo_test(test_dds SOURCES test_dds.cpp DEPS neuroservo::msgs neuroservo::dds)
