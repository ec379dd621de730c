# `neuroservo train` and `neuroservo eval control`: the built CLI on a tiny network and tiny sets.
if(TARGET neuroservo AND TARGET neuroservo_regions)
  neuroservo_test(test_train_cli SOURCES test_train_cli.cpp DEPS neuroservo::regions neuroservo::snn
                  nlohmann_json::nlohmann_json)
  add_dependencies(test_train_cli neuroservo)
  neuroservo_test(test_train_v1 SOURCES test_train_v1.cpp
                  DEPS neuroservo::regions neuroservo::snn nlohmann_json::nlohmann_json
                       ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
  target_include_directories(test_train_v1 PRIVATE ${HDF5_INCLUDE_DIRS})
  add_dependencies(test_train_v1 neuroservo)
  neuroservo_test(test_train_ppo_cli SOURCES test_train_ppo_cli.cpp
                  DEPS neuroservo::regions neuroservo::snn nlohmann_json::nlohmann_json)
  add_dependencies(test_train_ppo_cli neuroservo)
  neuroservo_test(test_train_ppo_slow SOURCES test_train_ppo_slow.cpp
                  DEPS neuroservo::snn nlohmann_json::nlohmann_json LABELS slow TIMEOUT 1200)
  add_dependencies(test_train_ppo_slow neuroservo)
endif()
# The shipped models and their snn configs (models/, deploy/config/snn/).
if(TARGET neuroservo-v1 AND TARGET neuroservo_regions)
  neuroservo_test(test_shipped_models SOURCES test_shipped_models.cpp DEPS neuroservo::snn)
  add_dependencies(test_shipped_models neuroservo-v1 neuroservo-vh neuroservo-cerebellum
                   neuroservo-pfc_predict neuroservo-pfc_summary neuroservo-pfc_plan)
endif()
