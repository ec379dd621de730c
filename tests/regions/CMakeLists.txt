# Unit tests of neuroservo::regions (the teachers), against the simulated rig in-process (its
# exact calibration from neuroservo::evaluation).
if(TARGET neuroservo_evaluation)
  neuroservo_test(test_regions
    SOURCES test_regions.cpp test_service_config.cpp
    DEPS neuroservo::regions neuroservo::sim neuroservo::evaluation yaml-cpp)
endif()
neuroservo_test(test_backends SOURCES test_backends.cpp DEPS neuroservo::regions)
neuroservo_test(test_view_tracker SOURCES test_view_tracker.cpp DEPS neuroservo::regions)
neuroservo_test(test_shadow SOURCES test_shadow.cpp DEPS neuroservo::regions)
neuroservo_test(test_cerebellum_snn SOURCES test_cerebellum_snn.cpp DEPS neuroservo::regions neuroservo::snn)
neuroservo_test(test_prediction_snn SOURCES test_prediction_snn.cpp DEPS neuroservo::regions neuroservo::snn)
neuroservo_test(test_summary_snn SOURCES test_summary_snn.cpp DEPS neuroservo::regions neuroservo::snn)
if(TARGET neuroservo_evaluation)
  neuroservo_test(test_planning_snn SOURCES test_planning_snn.cpp
    DEPS neuroservo::regions neuroservo::snn neuroservo::sim neuroservo::evaluation)
endif()
neuroservo_test(test_vh_snn SOURCES test_vh_snn.cpp DEPS neuroservo::regions neuroservo::snn neuroservo::geometry)
neuroservo_test(test_visual_cortex_fovea SOURCES test_visual_cortex_fovea.cpp DEPS neuroservo::regions neuroservo::snn)
