neuroservo_test(test_dds SOURCES test_dds.cpp DEPS neuroservo::msgs neuroservo::dds)
neuroservo_test(test_dds_raw SOURCES test_raw.cpp DEPS neuroservo::msgs neuroservo::msgs_schemas neuroservo::dds)
neuroservo_test(test_dds_flow SOURCES test_dds_flow.cpp DEPS neuroservo::msgs neuroservo::dds)
