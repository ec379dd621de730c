# `neuroservo train` and `neuroservo eval control`: the built CLI on a tiny network and tiny sets.
if(TARGET neuroservo AND TARGET neuroservo_regions)
  neuroservo_test(test_train_cli SOURCES test_train_cli.cpp DEPS neuroservo::regions neuroservo::snn
                  nlohmann_json::nlohmann_json)
  add_dependencies(test_train_cli neuroservo)
endif()
