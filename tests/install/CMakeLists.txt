# `cmake --install` of this build into a temporary prefix, then the installed CLI and services run
# from another folder (defaults from the prefix's share/neuroservo, or from $NEUROSERVO_HOME).
# Needs every installed program built: neuroservo_installed (cmake/NeuroservoInstall.cmake).
neuroservo_test(test_install SOURCES test_install.cpp DEPS nlohmann_json::nlohmann_json
                LABELS integration TIMEOUT 300)
target_compile_definitions(test_install PRIVATE NEUROSERVO_CMAKE_COMMAND="${CMAKE_COMMAND}")
add_dependencies(test_install neuroservo_installed)
