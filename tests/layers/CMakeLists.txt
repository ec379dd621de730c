# Layering (docs/ARCHITECTURE.md): the build's tests fail when an include points up a layer.
add_test(NAME Layers.IncludesPointDown
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Layers.IncludesPointDown PROPERTIES LABELS unit)
