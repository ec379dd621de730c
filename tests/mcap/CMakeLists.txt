neuroservo_test(test_mcap SOURCES test_mcap.cpp DEPS neuroservo::mcap)
