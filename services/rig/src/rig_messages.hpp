#pragma once
/// Conversions between the rig model (sim/) and its messages.
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/sim/rig.hpp>
#include <opencv2/core.hpp>

#include <cstring>

namespace neuroservo::rig {

inline void fill_pose(msg::ObjectPose& m, const sim::Pose& pose, const geometry::Cylinder& c) {
  for (int i = 0; i < 3; ++i) {
    m.p()[i] = c.p[i];
    m.d()[i] = c.d[i];
  }
  m.yaw(pose.yaw_rad);
  m.pitch(pose.pitch_rad);
  m.radius(c.radius);
  m.length(c.length);
}

inline msg::RigTruth to_message(const sim::Truth& t, const sim::Drive& drive,
                                const msg::MessageHeader& header) {
  msg::RigTruth m;
  m.header(header);
  fill_pose(m.a(), t.pose[0], t.cylinder[0]);
  fill_pose(m.b(), t.pose[1], t.cylinder[1]);
  msg::put_state(t.x, m.x());
  for (int o = 0; o < task::kObjects; ++o)
    for (int c = 0; c < task::kCameras; ++c) m.radius_px()[task::view(o, c)] = t.radius_px(o, c);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) m.jacobian_u()[3 * r + c] = t.J_u(r, c);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      m.jacobian_alpha_a()[2 * r + c] = t.J_alpha[0](r, c);
      m.jacobian_alpha_b()[2 * r + c] = t.J_alpha[1](r, c);
    }
  m.distance_valid(t.closest.has_value());
  if (t.closest) {
    for (int i = 0; i < 3; ++i) m.s()[i] = t.closest->s[i];
    m.r(t.closest->r);
    m.overlap(t.closest->overlap);
  }
  msg::put_drive(drive, m.drive());
  return m;
}

inline void fill_image(msg::CameraImage& m, const sim::Rig& rig, int camera, const cv::Mat& img) {
  const auto& cam = rig.camera(camera);
  m.camera(static_cast<std::uint32_t>(camera + 1));
  m.width(static_cast<std::uint32_t>(img.cols));
  m.height(static_cast<std::uint32_t>(img.rows));
  m.magnification(cam.config().magnification);
  m.pixel_pitch_um(cam.config().pixel_pitch_um * cam.config().downscale);
  auto& data = m.data();
  data.resize(static_cast<std::size_t>(img.cols) * img.rows);
  if (img.isContinuous()) {
    std::memcpy(data.data(), img.data, data.size());
  } else {
    for (int r = 0; r < img.rows; ++r) std::memcpy(data.data() + r * img.cols, img.ptr(r), img.cols);
  }
}

}  // namespace neuroservo::rig
