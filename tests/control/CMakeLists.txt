# Tests of neuroservo::control (SPEC §3 teacher controllers). All fast: label unit, but for the
# reproduction of the shipped gains file (slow).
neuroservo_test(test_control_saturation SOURCES test_saturation.cpp DEPS neuroservo::control)
neuroservo_test(test_control_repulsion SOURCES test_repulsion.cpp DEPS neuroservo::control)
neuroservo_test(test_control_planner SOURCES test_planner.cpp DEPS neuroservo::control)
neuroservo_test(test_control_tuning SOURCES test_tuning.cpp DEPS neuroservo::control)
neuroservo_test(test_control_comparison SOURCES test_comparison.cpp DEPS neuroservo::control)
neuroservo_test(test_control_gains_update SOURCES test_gains_update.cpp DEPS neuroservo::control)
# `neuroservo tune`, the built CLI.
if(TARGET neuroservo)
  neuroservo_test(test_control_tune SOURCES test_tune_cli.cpp DEPS neuroservo::control)
  add_dependencies(test_control_tune neuroservo)
  neuroservo_test(test_control_tune_reproduce SOURCES test_tune_reproduce.cpp
                  DEPS neuroservo::control LABELS slow)
  add_dependencies(test_control_tune_reproduce neuroservo)
endif()
