#include "core/geometry/se3.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace devo {

Pose MakePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Pose pose = Pose::Identity();
  pose.topLeftCorner<3, 3>() = rotation;
  pose.topRightCorner<3, 1>() = translation;
  return pose;
}

Pose InverseRigid(const Pose& a_from_b) {
  const Eigen::Matrix3d r_t = a_from_b.topLeftCorner<3, 3>().transpose();
  return MakePose(r_t, -r_t * a_from_b.topRightCorner<3, 1>());
}

double RotationAngleRad(const Eigen::Matrix3d& rotation) {
  const double c = 0.5 * (rotation.trace() - 1.0);
  const Eigen::Vector3d axis(rotation(2, 1) - rotation(1, 2), rotation(0, 2) - rotation(2, 0),
                             rotation(1, 0) - rotation(0, 1));
  return std::atan2(0.5 * axis.norm(), c);
}

double OrthonormalityError(const Eigen::Matrix3d& rotation) {
  return (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) s(2, 2) = -1.0;
  return svd.matrixU() * s * svd.matrixV().transpose();
}

Pose MotionShare(const Pose& motion, double alpha) {
  const Eigen::AngleAxisd rotation(Eigen::Matrix3d(motion.topLeftCorner<3, 3>()));
  return MakePose(Eigen::AngleAxisd(alpha * rotation.angle(), rotation.axis()).toRotationMatrix(),
                  alpha * motion.topRightCorner<3, 1>());
}

}  // namespace devo
