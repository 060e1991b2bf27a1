// Rigid-transform helpers on Eigen. Convention: a transform is named `a_from_b` and maps
// points of frame b into frame a, `p_a = a_from_b * p_b`. Poses are homogeneous 4x4 matrices
// (double), the form in which KITTI files store them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace devo {

using Pose = Eigen::Matrix4d;

/// Builds a homogeneous pose from a rotation and a translation.
Pose MakePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);

/// Inverse of a rigid transform: (R, t)^-1 = (R^T, -R^T t). Exact only for orthonormal R.
Pose InverseRigid(const Pose& a_from_b);

/// Rotation angle of R in radians, atan2(|vee(R - R^T)| / 2, (trace(R) - 1) / 2).
/// Unlike acos((trace - 1) / 2) this stays accurate for small angles and for rotation blocks
/// rounded in a file (an error of 1e-7 in the trace moves the acos form by ~0.02 deg).
double RotationAngleRad(const Eigen::Matrix3d& rotation);

/// The share `alpha` of a motion: its rotation angle (about the same axis) and its translation
/// times alpha; 0 gives the identity, 1 the motion itself.
Pose MotionShare(const Pose& motion, double alpha);

/// Largest absolute entry of R^T R - I (0 for an exact rotation).
double OrthonormalityError(const Eigen::Matrix3d& rotation);

/// The rotation nearest to `m` in the Frobenius norm (SVD projection onto SO(3)).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace devo
