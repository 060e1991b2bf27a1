// The procedural street world: a textured road and ground plane, building facades (bricks,
// plaster with windows), walls, poles, crates, parked cars, and cars that drive; a sky at
// infinity. The suburb look lays out another street: houses set back behind lawns, hedges,
// and trees (trunks with leafy crowns). Geometry is analytic (planes, yaw-oriented boxes,
// vertical cylinders, spheres) and rays are intersected exactly; textures are band-limited by
// the pixel footprint.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/synth/camera_path.h"
#include "core/synth/look.h"

namespace devo::synth {

enum class Material { kGround, kBrick, kPlaster, kConcrete, kMetal, kCrate, kCarBody, kLeaves };

/// A box standing on or above the ground, rotated by `yaw_rad` about the vertical axis.
struct Box {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< world frame (y down)
  Eigen::Vector3d half = Eigen::Vector3d::Ones();    ///< half extents along its own x (across), y
                                                     ///< (height), z (along yaw)
  double yaw_rad = 0.0;
  double cos_yaw = 1.0, sin_yaw = 0.0;  ///< cached by SetYaw
  Material material = Material::kConcrete;
  Eigen::Vector3f colour = Eigen::Vector3f::Constant(0.5f);  ///< base colour
  uint32_t id = 0;                                           ///< texture seed and object id

  void SetYaw(double yaw) {
    yaw_rad = yaw;
    cos_yaw = std::cos(yaw);
    sin_yaw = std::sin(yaw);
  }
  /// Box frame -> world rotation applied to a vector (rotation about the vertical axis).
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& v) const {
    return {cos_yaw * v.x() + sin_yaw * v.z(), v.y(), -sin_yaw * v.x() + cos_yaw * v.z()};
  }
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& v) const {
    return {cos_yaw * v.x() - sin_yaw * v.z(), v.y(), sin_yaw * v.x() + cos_yaw * v.z()};
  }
};

/// A vertical cylinder from y_top to y_bottom (y down, so y_top < y_bottom).
struct Cylinder {
  double x = 0.0, z = 0.0, radius = 0.1, y_top = 0.0, y_bottom = 0.0;
  Eigen::Vector3f colour = Eigen::Vector3f::Constant(0.5f);
  uint32_t id = 0;
};

/// A sphere (a tree's crown: leaves, shaded by their own fine texture).
struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 1.0;
  Eigen::Vector3f colour = Eigen::Vector3f::Constant(0.3f);
  uint32_t id = 0;
};

/// Nearest t > 0 where origin + t * direction enters `s`; false on a miss or from inside.
bool IntersectSphere(const Sphere& s, const Eigen::Vector3d& origin,
                     const Eigen::Vector3d& direction, double* t_hit);

/// A car driving along the road: arc length s(t) = s0 + speed * t on lateral offset `lane_m`
/// (negative: left of the centreline), facing along the road or against it.
struct MovingCar {
  double s0_m = 0.0, speed_m_per_frame = 1.0, lane_m = 0.0;
  bool oncoming = false;
  Box body;  ///< size, colour and id; its pose is computed per frame
};

struct RayHit {
  double t = 0.0;  ///< ray parameter; with direction (x, y, 1) in camera terms, the depth
  bool sky = true;
  bool moving = false;
  Eigen::Vector3f colour = Eigen::Vector3f::Zero();
};

class StreetWorld {
 public:
  StreetWorld(const CameraPath& path, uint64_t seed, int moving_cars, const Look& look = Look());

  /// Boxes and cylinders near `world_from_cam` at `frame` (static ones within 160 m ahead,
  /// and the moving cars at their positions of that frame), for fast repeated ray casting.
  struct View {
    std::vector<Box> boxes;
    std::vector<double> box_radius;  ///< bounding-sphere radius, for a cheap early reject
    std::vector<bool> box_moving;
    std::vector<Cylinder> cylinders;
    std::vector<Sphere> spheres;
    Eigen::Vector3d origin;
  };
  View ViewAt(const Pose& world_from_cam, size_t frame) const;

  /// Nearest hit of the ray origin + t * direction (t > 0) in `view`, shaded. The pixel
  /// footprint `footprint_per_t` (metres per pixel at t = 1, along the ray) band-limits the
  /// textures. Sky when nothing is hit.
  RayHit Trace(const View& view, const Eigen::Vector3d& direction, double footprint_per_t) const;

  /// Colour of the sky in a (world) direction: depends on the direction only.
  Eigen::Vector3f Sky(const Eigen::Vector3d& direction) const;

  const std::vector<Box>& static_boxes() const { return boxes_; }
  const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  const std::vector<Sphere>& spheres() const { return spheres_; }
  const std::vector<MovingCar>& moving_cars() const { return cars_; }
  double ground_y() const { return ground_y_; }
  /// The look as this world draws it (the summer's sun is drawn from the seed).
  const Look& look() const { return look_; }
  /// The road's mean brightness before its texture (0.30 but in the summer).
  float road_brightness() const { return road_base_; }
  /// Pose (centre, yaw) of moving car `i` at `frame`.
  Box CarAt(size_t i, size_t frame) const;
  /// Signed lateral distance from the centreline and arc length of a ground point; lateral
  /// is +inf when the point is far from the road.
  void RoadCoordinates(double x, double z, double* s_m, double* lateral_m) const;

 private:
  Eigen::Vector3f ShadeGround(const Eigen::Vector3d& p, double footprint) const;
  Eigen::Vector3f ShadeBox(const Box& box, const Eigen::Vector3d& local, int axis,
                           double footprint) const;
  Eigen::Vector3f ShadeCylinder(const Cylinder& c, const Eigen::Vector3d& p,
                                double footprint) const;
  Eigen::Vector3f ShadeLeaves(const Eigen::Vector3d& p, const Eigen::Vector3d& centre,
                              const Eigen::Vector3f& base, uint32_t id, double footprint) const;

  /// The light reaching a surface point of `normal` (the look's ambient and sun, with shadows).
  float Light(const View& view, const Eigen::Vector3d& p, const Eigen::Vector3d& normal) const;
  /// Whether the ray p + t d, t > 0, hits a box, cylinder or crown of `view` (a crown lets
  /// it through a gap between its leaves when the look is dappled).
  bool Occluded(const View& view, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const;
  /// Whether a shadow ray entering a crown at `q` meets a gap between the leaves there.
  bool LeafGap(const Sphere& crown, const Eigen::Vector3d& q) const;

  const CameraPath& path_;
  uint64_t seed_;
  Look look_;
  double ground_y_;
  float road_base_ = 0.30f;  ///< the road's mean brightness before its texture
  std::vector<Box> boxes_;
  std::vector<Cylinder> cylinders_;
  std::vector<Sphere> spheres_;
  std::vector<MovingCar> cars_;
  // Centreline segments indexed by a ground grid for RoadCoordinates.
  double cell_m_ = 8.0;
  double min_x_ = 0.0, min_z_ = 0.0;
  int grid_w_ = 0, grid_h_ = 0;
  std::vector<std::vector<uint32_t>> grid_;
};

}  // namespace devo::synth
