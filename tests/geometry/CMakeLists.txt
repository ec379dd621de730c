# Tests of neuroservo::geometry (and of the `neuroservo distance` CLI).
neuroservo_test(test_geometry_distance
  SOURCES test_geometry_distance.cpp
  DEPS neuroservo::geometry)
if(TARGET PkgConfig::FCL)
  neuroservo_test(test_geometry_fcl
    SOURCES test_geometry_fcl.cpp
    DEPS neuroservo::geometry PkgConfig::FCL)
endif()
neuroservo_test(test_geometry_features
  SOURCES test_geometry_features.cpp
  DEPS neuroservo::geometry)
if(TARGET neuroservo)
  neuroservo_test(test_geometry_cli
    SOURCES test_geometry_cli.cpp
    DEPS nlohmann_json::nlohmann_json)
  add_dependencies(test_geometry_cli neuroservo)
endif()
if(TARGET PkgConfig::FCL)
  neuroservo_test(test_geometry_sweep
    SOURCES test_geometry_sweep.cpp
    DEPS neuroservo::geometry PkgConfig::FCL
    LABELS slow
    TIMEOUT 3600)
endif()
