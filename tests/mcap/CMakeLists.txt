# common/mcap (the MCAP writer and reader) and the MCAP schemas generated from idl/.
neuroservo_test(test_mcap SOURCES test_mcap.cpp DEPS neuroservo::mcap)
neuroservo_test(test_mcap_schemas SOURCES test_schemas.cpp
                DEPS neuroservo::msgs_schemas neuroservo::msgs neuroservo::loop)
