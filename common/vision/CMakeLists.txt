# neuroservo::vision — classical image features of the two cylinders (SPEC §3 "Features"). Gets a
# cv::Mat, returns features: no dependency on the simulator (the same code runs on a real camera).
neuroservo_library(vision
  SOURCES src/features.cpp src/feature_stages.cpp
  DEPS opencv_core opencv_imgproc Eigen3::Eigen)
