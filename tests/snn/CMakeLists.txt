neuroservo_test(test_snn_coding SOURCES test_snn_coding.cpp DEPS neuroservo::snn)
