# neuroservo::geometry: spherical form (eq. 12), features -> Cartesian (eqs. 9–10), cylinder
# projection and support function, certified shortest distance with Ceres (eq. 11).
neuroservo_library(geometry
  SOURCES src/spherical.cpp src/features.cpp src/projection.cpp src/distance.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
