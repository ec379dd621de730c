neuroservo_test(test_snn_coding SOURCES test_snn_coding.cpp DEPS neuroservo::snn)
neuroservo_test(test_snn_network SOURCES test_snn_network.cpp DEPS neuroservo::snn)
neuroservo_test(test_snn_gradients SOURCES test_snn_gradients.cpp DEPS neuroservo::snn)
neuroservo_test(test_snn_model SOURCES test_snn_model.cpp DEPS neuroservo::snn)
