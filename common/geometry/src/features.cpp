#include "neuroservo/geometry/features.hpp"

#include <Eigen/Geometry>
#include <Eigen/QR>

#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::geometry {
namespace {

Eigen::CompleteOrthogonalDecomposition<ImageJacobian> decompose(const ImageJacobian& J) {
  if (!J.allFinite()) throw std::invalid_argument("cu_J_w: must be finite");
  Eigen::CompleteOrthogonalDecomposition<ImageJacobian> cod(J);
  if (cod.rank() < 3)
    throw std::invalid_argument("cu_J_w: must have full column rank 3 (the two cameras must see "
                                "all three axes), got rank " + std::to_string(cod.rank()));
  return cod;
}

Eigen::Vector4d angle_vector(const Eigen::Vector2d& alpha) {
  if (!alpha.allFinite()) throw std::invalid_argument("alpha: must be finite");
  return {std::cos(alpha[0]), std::sin(alpha[0]), std::cos(alpha[1]), std::sin(alpha[1])};
}

}  // namespace

Eigen::Vector3d relative_position(const ImageJacobian& J, const Eigen::Vector4d& u_a,
                                  const Eigen::Vector4d& u_b) {
  if (!u_a.allFinite()) throw std::invalid_argument("u_a: must be finite");
  if (!u_b.allFinite()) throw std::invalid_argument("u_b: must be finite");
  return decompose(J).solve(u_b - u_a);
}

Eigen::Vector3d view_axis(const ImageJacobian& J, int camera) {
  if (camera != 0 && camera != 1)
    throw std::invalid_argument("view_axis: camera must be 0 or 1, got " + std::to_string(camera));
  const Eigen::Vector3d w =
      J.row(2 * camera).transpose().cross(J.row(2 * camera + 1).transpose());
  const double n = w.norm();
  if (!(n > 1e-12 * J.row(2 * camera).norm() * J.row(2 * camera + 1).norm()))
    throw std::invalid_argument("view_axis: camera " + std::to_string(camera) +
                                "'s rows of cu_J_w are parallel or zero");
  return w / n;
}

Eigen::Vector3d axis_direction(const ImageJacobian& J, const Eigen::Vector2d& alpha) {
  const Eigen::Vector3d v = decompose(J).solve(angle_vector(alpha));
  const double n = v.norm();
  if (!(n > 0.0)) throw std::invalid_argument("alpha: J^+ c vanishes, direction undefined");
  return v / n;
}

Eigen::Vector3d axis_direction_exact(const ImageJacobian& J, const Eigen::Vector2d& alpha) {
  decompose(J);
  const Eigen::Vector4d c = angle_vector(alpha);
  const Eigen::Vector3d n1 = J.row(0).transpose() * -c[1] + J.row(1).transpose() * c[0];
  const Eigen::Vector3d n2 = J.row(2).transpose() * -c[3] + J.row(3).transpose() * c[2];
  Eigen::Vector3d d = n1.cross(n2);
  const double norm = d.norm();
  if (!(norm > 1e-12 * n1.norm() * n2.norm()))
    throw std::invalid_argument("alpha: the two image angles do not determine the axis "
                                "(constraints parallel)");
  d /= norm;
  // Sign: the projected axis must point along the seen directions (sum over both cameras, so
  // a camera that sees the axis end-on does not decide it).
  const double along = c.head<2>().dot(J.topRows<2>() * d) + c.tail<2>().dot(J.bottomRows<2>() * d);
  return along >= 0.0 ? d : Eigen::Vector3d(-d);
}

}  // namespace neuroservo::geometry
