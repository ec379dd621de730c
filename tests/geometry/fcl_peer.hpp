#pragma once
// FCL 0.7 as a peer: a finite Cylinder is fcl::Cylinderd(R, L) (centred, along z) moved to
// p + L/2 d with z rotated onto d. Everything stays in µm (FCL's GJK tolerances are absolute).
#include <fcl/fcl.h>

#include <Eigen/Geometry>

#include <memory>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry::geomtest {

inline fcl::CollisionObjectd fcl_object(const Cylinder& c) {
  auto shape = std::make_shared<fcl::Cylinderd>(c.radius, c.length);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), c.d).toRotationMatrix();
  tf.translation() = c.p + 0.5 * c.length * c.d;
  return fcl::CollisionObjectd(shape, tf);
}

struct FclAnswer {
  bool collide = false;
  double distance = 0.0;  // valid when !collide
};

inline FclAnswer fcl_distance(const fcl::CollisionObjectd& oa, const fcl::CollisionObjectd& ob) {
  FclAnswer out;
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  fcl::collide(&oa, &ob, creq, cres);
  out.collide = cres.isCollision();
  if (!out.collide) {
    fcl::DistanceRequestd dreq;
    dreq.enable_nearest_points = true;
    fcl::DistanceResultd dres;
    fcl::distance(&oa, &ob, dreq, dres);
    out.distance = dres.min_distance;
  }
  return out;
}

}  // namespace neuroservo::geometry::geomtest
