# Teacher services: strict config (fast, no DDS traffic), and the closed teacher loop as separate
# processes over loopback (own DDS domain).
if(TARGET neuroservo-v1)
  neuroservo_test(test_teacher_config SOURCES test_teacher_config.cpp)
  add_dependencies(test_teacher_config neuroservo-v1 neuroservo-vh neuroservo-pfc_predict
                   neuroservo-pfc_summary neuroservo-pfc_plan neuroservo-cerebellum)
endif()
if(TARGET neuroservo-rig AND TARGET neuroservo-v1)
  neuroservo_test(test_teacher_loop SOURCES test_teacher_loop.cpp
                  DEPS neuroservo::msgs neuroservo::loop neuroservo::evaluation neuroservo::sim nlohmann_json::nlohmann_json
                       Eigen3::Eigen
                  LABELS integration TIMEOUT 300)
  add_dependencies(test_teacher_loop neuroservo-rig neuroservo-gateway neuroservo-v1 neuroservo-vh
                   neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan
                   neuroservo-cerebellum neuroservo-episode-monitor)
endif()
if(TARGET neuroservo-rig AND TARGET neuroservo-v1)
  # The demo: the loop on the spiking networks (deploy/local.yaml), as `neuroservo launch` runs it.
  neuroservo_test(test_snn_demo SOURCES test_snn_demo.cpp DEPS neuroservo::dds nlohmann_json::nlohmann_json
                  LABELS integration TIMEOUT 300)
  add_dependencies(test_snn_demo neuroservo neuroservo-rig neuroservo-gateway neuroservo-v1
                   neuroservo-vh neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan
                   neuroservo-cerebellum neuroservo-episode-monitor)
endif()
