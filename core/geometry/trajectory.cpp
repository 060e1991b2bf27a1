#include "core/geometry/trajectory.h"

namespace devo {

Eigen::Matrix3Xd Trajectory::Positions() const {
  Eigen::Matrix3Xd positions(3, static_cast<Eigen::Index>(size()));
  for (size_t i = 0; i < size(); ++i) {
    positions.col(static_cast<Eigen::Index>(i)) = world_from_cam[i].topRightCorner<3, 1>();
  }
  return positions;
}

double Trajectory::PathLength() const {
  double length = 0.0;
  for (size_t i = 1; i < size(); ++i) {
    length +=
        (world_from_cam[i].topRightCorner<3, 1>() - world_from_cam[i - 1].topRightCorner<3, 1>())
            .norm();
  }
  return length;
}

}  // namespace devo
