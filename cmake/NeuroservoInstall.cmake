# The neuroservo home and `cmake --install` (docs/ARCHITECTURE.md, "The neuroservo home"):
#   <prefix>/bin                    neuroservo and every neuroservo-* service
#   <prefix>/share/neuroservo/      the home: the files the CLI and the services read by default
#     deploy/  config/  presets/  plot/  models/
# An executable finds the home from its own folder (common/io's home.hpp), so the same layout
# serves an install and $NEUROSERVO_HOME; a build tree uses its source tree instead.
include(GNUInstallDirs)

# Each folder of the home, as "<folder in the home>=<folder in the source tree>".
set(NEUROSERVO_HOME_LAYOUT
  "deploy=deploy"                 # launch files, service configs, deploy/fastdds/profiles.xml
  "config=config"                 # default configs (config/control/gains.yaml)
  "presets=common/snn/presets"    # network descriptions of the SNN presets
  "plot=tools/plot"               # plotting scripts (fig11.py)
  "models=models")                # trained SNN models (scripts/train-models rebuilds them)
set(NEUROSERVO_INSTALL_HOME "${CMAKE_INSTALL_DATADIR}/neuroservo")
# The home seen from bin/ (relative, so that `cmake --install --prefix P` may move it).
file(RELATIVE_PATH NEUROSERVO_HOME_FROM_BIN "${CMAKE_INSTALL_FULL_BINDIR}"
     "${CMAKE_INSTALL_FULL_DATADIR}/neuroservo")

# neuroservo_install(): installs every executable named neuroservo or neuroservo-* of the project
# (so a new service is installed without a list to keep; tests, benches and tools such as
# neuroservo_control_tune are not) and the home. Target neuroservo_installed builds what it
# installs (tests/install depends on it). Call it after the last add_subdirectory().
function(neuroservo_install)
  add_custom_target(neuroservo_installed)
  set(dirs ${PROJECT_SOURCE_DIR})
  while(dirs)
    list(POP_FRONT dirs dir)
    get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    list(APPEND dirs ${subdirs})
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(t ${targets})
      get_target_property(type ${t} TYPE)
      if(type STREQUAL "EXECUTABLE" AND t MATCHES "^neuroservo(-.+)?$")
        install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
        add_dependencies(neuroservo_installed ${t})
      endif()
    endforeach()
  endwhile()
  foreach(entry ${NEUROSERVO_HOME_LAYOUT})
    string(REPLACE "=" ";" pair "${entry}")
    list(GET pair 0 folder)
    list(GET pair 1 source)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${source}/ DESTINATION ${NEUROSERVO_INSTALL_HOME}/${folder}
            USE_SOURCE_PERMISSIONS PATTERN "__pycache__" EXCLUDE)
  endforeach()
endfunction()
