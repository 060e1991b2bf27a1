#include "core/synth/street_world.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/synth/noise.h"

namespace devo::synth {
namespace {

using Vec3f = Eigen::Vector3f;

constexpr double kRoadHalfM = 3.6;     // two lanes
constexpr double kSidewalkOutM = 6.2;  // sidewalk from the road edge to here
constexpr double kEps = 1e-9;

Vec3f Mix(const Vec3f& a, const Vec3f& b, float t) { return a + (b - a) * t; }

// Coverage of a band |x| < half_width, with edges softened over the pixel footprint.
float Band(double x, double half_width, double footprint) {
  const double soft = std::max(footprint, 0.004);
  return 1.0f - SmoothStep(half_width - 0.5 * soft, half_width + 0.5 * soft, std::fabs(x));
}

double Fract(double x) { return x - std::floor(x); }

// Windows on a facade: u along the facade, v height above ground (m). Returns coverage of
// glass and of frame, and the glass colour.
struct WindowSample {
  float glass = 0.0f, frame = 0.0f;
};

WindowSample Windows(double u, double v, double top_v, double footprint) {
  WindowSample w;
  if (v < 1.0 || v > top_v - 0.6) return w;
  const double floor_h = 3.2, spacing = 3.0, win_w = 1.3, win_h = 1.6, sill = 1.0;
  const double cu = (Fract(u / spacing) - 0.5) * spacing;                 // from window centre
  const double cv = Fract((v - sill) / floor_h) * floor_h - 0.5 * win_h;  // from window centre
  const float detail = DetailWeight(spacing, footprint);
  const float outer =
      Band(cu, 0.5 * win_w + 0.08, footprint) * Band(cv, 0.5 * win_h + 0.08, footprint);
  const float inner = Band(cu, 0.5 * win_w, footprint) * Band(cv, 0.5 * win_h, footprint);
  w.glass = detail * inner;
  w.frame = detail * std::max(0.0f, outer - inner);
  return w;
}

Vec3f Glass(double u, double v, double footprint, uint64_t seed) {
  const float n = FractalNoise(u, v, 1.5, 4, footprint, seed);
  const float g = static_cast<float>(0.16 + 0.05 * Fract(v / 3.2) + 0.25 * n);
  return Vec3f(g * 0.9f, g, g * 1.15f);
}

// Foliage at surface coordinates (u, v): clumps of leaves with dark gaps between them, and
// single leaves; both fade into the mean colour where the pixel footprint cannot resolve them.
Vec3f Leaves(double u, double v, const Vec3f& base, uint64_t seed, double fp) {
  const float clumps = FractalNoise(u, v, 0.8, 3, fp, seed);
  const float leaves = FractalNoise(u, v, 0.1, 3, fp, seed + 1);
  const float gap = SmoothStep(0.05, 0.3, clumps + 0.5f * leaves) * DetailWeight(0.8, fp);
  const Vec3f lit = base * (1.0f + 0.6f * clumps + 0.8f * leaves);
  return Mix(lit, base * 0.3f, gap);
}

// Ray-box intersection in the box frame (slab test). Returns entry t and entry axis.
bool IntersectBox(const Box& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t_hit,
                  int* axis, Eigen::Vector3d* local_hit) {
  const Eigen::Vector3d ol = b.ToLocal(o - b.centre);
  const Eigen::Vector3d dl = b.ToLocal(d);
  double t0 = -std::numeric_limits<double>::infinity(),
         t1 = std::numeric_limits<double>::infinity();
  int entry = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(dl[i]) < 1e-15) {
      if (std::fabs(ol[i]) > b.half[i]) return false;
      continue;
    }
    double a = (-b.half[i] - ol[i]) / dl[i], c = (b.half[i] - ol[i]) / dl[i];
    if (a > c) std::swap(a, c);
    if (a > t0) {
      t0 = a;
      entry = i;
    }
    t1 = std::min(t1, c);
    if (t0 > t1) return false;
  }
  if (t0 <= kEps || entry < 0) return false;  // behind, or the camera is inside
  *t_hit = t0;
  *axis = entry;
  *local_hit = ol + t0 * dl;
  return true;
}

// The ray o + t d against the sphere of radius r about `centre` (a bounding sphere): the ray
// parameter of its closest approach, and whether it passes clear of the sphere there.
struct Approach {
  double along;
  bool misses;
};
Approach ClosestApproach(const Eigen::Vector3d& centre, double r, const Eigen::Vector3d& o,
                         const Eigen::Vector3d& d, double d2) {
  const Eigen::Vector3d oc = centre - o;
  const double along = oc.dot(d) / d2;
  return {along, (oc - along * d).squaredNorm() > r * r};
}

bool IntersectCylinder(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                       double* t_hit) {
  const double ox = o.x() - c.x, oz = o.z() - c.z;
  const double a = d.x() * d.x() + d.z() * d.z();
  if (a < 1e-18) return false;
  const double b = 2.0 * (ox * d.x() + oz * d.z());
  const double cc = ox * ox + oz * oz - c.radius * c.radius;
  const double disc = b * b - 4.0 * a * cc;
  if (disc < 0.0 || cc <= 0.0) return false;  // miss, or the camera is inside
  const double t = (-b - std::sqrt(disc)) / (2.0 * a);
  if (t <= kEps) return false;
  const double y = o.y() + t * d.y();
  if (y < c.y_top || y > c.y_bottom) return false;
  *t_hit = t;
  return true;
}

}  // namespace

bool IntersectSphere(const Sphere& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double* t_hit) {
  const Eigen::Vector3d oc = o - s.centre;
  const double a = d.squaredNorm();
  const double b = oc.dot(d);
  const double c = oc.squaredNorm() - s.radius * s.radius;
  if (c <= 0.0 || a < 1e-18) return false;  // the camera is inside, or no direction
  const double disc = b * b - a * c;
  if (disc < 0.0) return false;
  const double t = (-b - std::sqrt(disc)) / a;
  if (t <= kEps) return false;
  *t_hit = t;
  return true;
}

StreetWorld::StreetWorld(const CameraPath& path, uint64_t seed, int moving_cars, const Look& look)
    : path_(path), seed_(seed), look_(look), ground_y_(path.options().camera_height_m) {
  std::mt19937_64 rng(seed * 0xD1B54A32D192ED03ULL + 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  uint32_t next_id = 1;
  const double length = path.length_m();
  if (look.vary_sun_and_road) {
    // From a generator of their own, so that the layout's draws stay those of the suburb.
    std::mt19937_64 look_rng(seed * 0x94D049BB133111EBULL + 29);
    std::uniform_real_distribution<double> v(0.0, 1.0);
    const double elevation = (35.0 + 25.0 * v(look_rng)) * M_PI / 180.0;
    const double azimuth = 2.0 * M_PI * v(look_rng);
    look_.sun = Eigen::Vector3d(std::cos(elevation) * std::sin(azimuth), -std::sin(elevation),
                                std::cos(elevation) * std::cos(azimuth));
    road_base_ = static_cast<float>(0.30 + 0.30 * v(look_rng));
  }

  // Mean curvature over [s, s + len]: straight boxes on the inner side of a curve come
  // closer to the road by the sagitta len^2 k / 8, so long ones are shortened.
  auto fit_length = [&](double s, double len, double clearance) {
    const double k = std::fabs(path.At(s + len).heading_rad - path.At(s).heading_rad) / len;
    if (k * len * len / 8.0 > clearance) len = std::sqrt(8.0 * clearance / std::max(k, 1e-9));
    return std::max(len, 3.0);
  };
  auto place = [&](double s, double len, double side, double setback, Box box) {
    const CentrelinePoint c = path.At(s + 0.5 * len);
    box.SetYaw(c.heading_rad);
    box.centre = Eigen::Vector3d(c.x, ground_y_ - box.half.y(), c.z) +
                 side * (setback + box.half.x()) * RightOf(c.heading_rad);
    box.id = next_id++;
    boxes_.push_back(box);
  };

  const Vec3f brick_colours[] = {
      {0.55f, 0.27f, 0.20f}, {0.62f, 0.40f, 0.28f}, {0.72f, 0.60f, 0.45f}, {0.45f, 0.22f, 0.18f}};
  const Vec3f plaster_colours[] = {{0.85f, 0.82f, 0.72f},
                                   {0.75f, 0.78f, 0.80f},
                                   {0.80f, 0.70f, 0.55f},
                                   {0.65f, 0.72f, 0.62f},
                                   {0.90f, 0.88f, 0.85f}};
  const Vec3f car_colours[] = {{0.70f, 0.08f, 0.08f}, {0.12f, 0.20f, 0.55f}, {0.85f, 0.85f, 0.85f},
                               {0.15f, 0.15f, 0.15f}, {0.55f, 0.55f, 0.58f}, {0.20f, 0.45f, 0.25f}};

  // A brick or plaster building at s on `side`: its setback from the centreline, length along
  // the road, depth across it and height drawn from the ranges given. Returns its length.
  struct Ranges {
    double setback_lo, setback_hi, len_lo, len_hi, across_lo, across_hi, height_lo, height_hi;
  };
  auto building = [&](double s, double side, const Ranges& r) {
    const double setback = uniform(r.setback_lo, r.setback_hi);
    const double len = fit_length(s, uniform(r.len_lo, r.len_hi), setback - 6.4);
    Box b;
    b.half = Eigen::Vector3d(0.5 * uniform(r.across_lo, r.across_hi),
                             0.5 * uniform(r.height_lo, r.height_hi), 0.5 * len);
    const bool brick = u(rng) < 0.5;
    b.material = brick ? Material::kBrick : Material::kPlaster;
    b.colour = brick ? brick_colours[rng() % 4] : plaster_colours[rng() % 5];
    place(s, len, side, setback, b);
    return len;
  };
  // A wall or hedge along the road at s on `side`, 0.3 m clear of a curve's inner side: its
  // length and height drawn from the ranges given, then its colour.
  struct Wall {
    double len_lo, len_hi, half_across, height_lo, height_hi, setback;
  };
  auto low_wall = [&](double s, double side, const Wall& w, Material material, const auto& colour) {
    const double len = fit_length(s, uniform(w.len_lo, w.len_hi), 0.3);
    Box b;
    b.half = Eigen::Vector3d(w.half_across, 0.5 * uniform(w.height_lo, w.height_hi), 0.5 * len);
    b.material = material;
    b.colour = colour();
    place(s, len, side, w.setback, b);
    return len;
  };
  const Vec3f leaf_colours[] = {
      {0.16f, 0.26f, 0.09f}, {0.22f, 0.32f, 0.12f}, {0.27f, 0.33f, 0.13f}, {0.34f, 0.30f, 0.12f}};
  // The suburb: a house behind its lawn, a hedge along a plot, or an open lot; then a row of
  // trees on the verge and some in the gardens (a trunk, a crown of one or two spheres).
  auto suburb = [&](double side) {
    for (double s = uniform(2.0, 10.0); s < length - 10.0;) {
      const double kind = u(rng);
      if (kind < 0.5) {
        const double len = building(s, side, {10.0, 25.0, 8.0, 16.0, 8.0, 12.0, 5.0, 10.0});
        s += len + uniform(3.0, 12.0);
      } else if (kind < 0.7) {
        const double len = low_wall(
            s, side, {6.0, 20.0, 0.4, 0.9, 1.8, 6.6}, Material::kLeaves,
            [&] { return leaf_colours[rng() % 3] * static_cast<float>(uniform(0.8, 1.1)); });
        s += len + uniform(1.0, 6.0);
      } else {
        s += uniform(8.0, 20.0);
      }
    }
    for (double s = uniform(2.0, 8.0); s < length; s += uniform(5.0, 14.0)) {
      const CentrelinePoint c = path.At(s);
      const double lateral = u(rng) < 0.35 ? uniform(11.0, 22.0) : uniform(6.9, 9.0);
      const Eigen::Vector3d p =
          Eigen::Vector3d(c.x, 0, c.z) + side * lateral * RightOf(c.heading_rad);
      const double trunk_m = uniform(1.8, 3.5) * look.tree_scale,
                   crown_m = uniform(1.4, 3.2) * look.tree_scale;
      Cylinder trunk;
      trunk.x = p.x();
      trunk.z = p.z();
      trunk.radius = uniform(0.1, 0.25) * look.tree_scale;
      trunk.y_bottom = ground_y_;
      trunk.y_top = ground_y_ - trunk_m - 0.5 * crown_m;
      trunk.colour = Vec3f(0.30f, 0.25f, 0.20f) * static_cast<float>(uniform(0.8, 1.2));
      trunk.id = next_id++;
      cylinders_.push_back(trunk);
      Sphere crown;
      crown.centre = Eigen::Vector3d(p.x(), ground_y_ - trunk_m - 0.8 * crown_m, p.z());
      crown.radius = crown_m;
      crown.colour = leaf_colours[rng() % 4] * static_cast<float>(uniform(0.8, 1.15));
      crown.id = next_id++;
      spheres_.push_back(crown);
      if (u(rng) < 0.6) {  // a second, smaller lobe: crowns are not balls
        Sphere lobe = crown;
        lobe.radius = crown_m * uniform(0.5, 0.8);
        lobe.centre +=
            Eigen::Vector3d(uniform(-0.7, 0.7), uniform(-0.9, 0.2), uniform(-0.7, 0.7)) * crown_m;
        lobe.id = next_id++;
        spheres_.push_back(lobe);
      }
    }
  };

  for (const double side : {1.0, -1.0}) {
    // Facades and walls (the suburb: houses, hedges and trees).
    if (look.suburb) suburb(side);
    for (double s = uniform(2.0, 8.0); !look.suburb && s < length - 10.0;) {
      const double kind = u(rng);
      if (kind < 0.72) {
        const double len = building(s, side, {7.0, 9.5, 8.0, 24.0, 8.0, 14.0, 6.0, 22.0});
        s += len + uniform(0.5, 5.0);
      } else if (kind < 0.87) {
        const double len =
            low_wall(s, side, {10.0, 30.0, 0.15, 1.2, 2.4, 6.5}, Material::kConcrete,
                     [&] { return Vec3f::Constant(static_cast<float>(uniform(0.5, 0.7))); });
        s += len + uniform(0.5, 4.0);
      } else {
        s += uniform(8.0, 25.0);  // an open lot
      }
    }
    // Poles on the sidewalk.
    for (double s = uniform(5.0, 15.0); s < length; s += uniform(18.0, 32.0)) {
      const CentrelinePoint c = path.At(s);
      const Eigen::Vector3d p = Eigen::Vector3d(c.x, 0, c.z) + side * 5.6 * RightOf(c.heading_rad);
      Cylinder cyl;
      cyl.x = p.x();
      cyl.z = p.z();
      cyl.radius = uniform(0.09, 0.14);
      cyl.y_bottom = ground_y_;
      cyl.y_top = ground_y_ - uniform(5.0, 8.0);
      cyl.colour = Vec3f::Constant(static_cast<float>(uniform(0.35, 0.6)));
      cyl.id = next_id++;
      cylinders_.push_back(cyl);
    }
    // Crates and parked cars.
    for (double s = uniform(3.0, 10.0); s < length; s += uniform(6.0, 16.0)) {
      const double r = u(rng);
      Box b;
      if (r < 0.3) {
        const double size = uniform(0.4, 1.2);
        b.half = Eigen::Vector3d(0.5 * size, 0.5 * uniform(0.4, 1.2), 0.5 * size);
        b.material = Material::kCrate;
        b.colour = Vec3f(0.55f, 0.40f, 0.25f) * static_cast<float>(uniform(0.8, 1.1));
        place(s, 2.0 * b.half.z(), side, 5.95 - b.half.x(), b);
      } else if (r < 0.65) {
        b.half = Eigen::Vector3d(0.88, 0.75, 2.15);
        b.material = Material::kCarBody;
        b.colour = car_colours[rng() % 6];
        place(s, 4.3, side, 3.5, b);
      }
    }
  }

  // Moving cars: one pulling away ahead in the camera's lane, the others oncoming.
  for (int i = 0; i < moving_cars; ++i) {
    MovingCar car;
    car.body.half = Eigen::Vector3d(0.88, 0.72, 2.2);
    car.body.material = Material::kCarBody;
    car.body.colour = car_colours[(i + 2) % 6];
    car.body.id = 100000 + static_cast<uint32_t>(i);
    if (i == 0) {
      car.s0_m = 15.0;
      car.speed_m_per_frame = 1.7;
      car.lane_m = path.options().lane_offset_m;
    } else {
      car.s0_m = 70.0 + 110.0 * (i - 1) + uniform(0.0, 40.0);
      car.speed_m_per_frame = -uniform(0.8, 1.3);
      car.lane_m = -path.options().lane_offset_m;
      car.oncoming = true;
    }
    cars_.push_back(car);
  }

  // Ground grid of centreline segments for RoadCoordinates.
  const auto& cl = path.centreline();
  double max_x = -1e300, max_z = -1e300;
  min_x_ = 1e300;
  min_z_ = 1e300;
  for (const auto& p : cl) {
    min_x_ = std::min(min_x_, p.x);
    min_z_ = std::min(min_z_, p.z);
    max_x = std::max(max_x, p.x);
    max_z = std::max(max_z, p.z);
  }
  const double pad = 20.0;
  min_x_ -= pad;
  min_z_ -= pad;
  grid_w_ = static_cast<int>((max_x + pad - min_x_) / cell_m_) + 1;
  grid_h_ = static_cast<int>((max_z + pad - min_z_) / cell_m_) + 1;
  grid_.assign(static_cast<size_t>(grid_w_) * grid_h_, {});
  const double reach = 10.0;
  for (size_t i = 0; i + 1 < cl.size(); ++i) {
    const int x0 = static_cast<int>((std::min(cl[i].x, cl[i + 1].x) - reach - min_x_) / cell_m_);
    const int x1 = static_cast<int>((std::max(cl[i].x, cl[i + 1].x) + reach - min_x_) / cell_m_);
    const int z0 = static_cast<int>((std::min(cl[i].z, cl[i + 1].z) - reach - min_z_) / cell_m_);
    const int z1 = static_cast<int>((std::max(cl[i].z, cl[i + 1].z) + reach - min_z_) / cell_m_);
    for (int gz = std::max(z0, 0); gz <= std::min(z1, grid_h_ - 1); ++gz) {
      for (int gx = std::max(x0, 0); gx <= std::min(x1, grid_w_ - 1); ++gx) {
        grid_[static_cast<size_t>(gz) * grid_w_ + gx].push_back(static_cast<uint32_t>(i));
      }
    }
  }
}

void StreetWorld::RoadCoordinates(double x, double z, double* s_m, double* lateral_m) const {
  *s_m = 0.0;
  *lateral_m = std::numeric_limits<double>::infinity();
  const int gx = static_cast<int>((x - min_x_) / cell_m_);
  const int gz = static_cast<int>((z - min_z_) / cell_m_);
  if (gx < 0 || gz < 0 || gx >= grid_w_ || gz >= grid_h_) return;
  const auto& cl = path_.centreline();
  double best = std::numeric_limits<double>::infinity();
  for (const uint32_t i : grid_[static_cast<size_t>(gz) * grid_w_ + gx]) {
    const CentrelinePoint& a = cl[i];
    const CentrelinePoint& b = cl[i + 1];
    const double ex = b.x - a.x, ez = b.z - a.z;
    const double len2 = ex * ex + ez * ez;
    const double f = std::clamp(((x - a.x) * ex + (z - a.z) * ez) / len2, 0.0, 1.0);
    const double px = a.x + f * ex - x, pz = a.z + f * ez - z;
    const double dist2 = px * px + pz * pz;
    if (dist2 < best) {
      best = dist2;
      *s_m = a.s_m + f * (b.s_m - a.s_m);
      // Right of the direction e = (ex, ez) is (ez, -ex) on the ground: the sign of the
      // offset's component along it.
      const double sign = ((x - a.x) * ez - (z - a.z) * ex) >= 0.0 ? 1.0 : -1.0;
      *lateral_m = sign * std::sqrt(dist2);
    }
  }
}

Box StreetWorld::CarAt(size_t i, size_t frame) const {
  const MovingCar& car = cars_[i];
  Box b = car.body;
  const double s = car.s0_m + car.speed_m_per_frame * static_cast<double>(frame);
  const CentrelinePoint c = path_.At(s);
  b.SetYaw(c.heading_rad + (car.oncoming ? M_PI : 0.0));
  b.centre = Eigen::Vector3d(c.x, ground_y_ - b.half.y() - 0.15, c.z) +
             car.lane_m * RightOf(c.heading_rad);
  return b;
}

StreetWorld::View StreetWorld::ViewAt(const Pose& world_from_cam, size_t frame) const {
  View v;
  v.origin = world_from_cam.topRightCorner<3, 1>();
  const Eigen::Vector3d forward = world_from_cam.block<3, 1>(0, 2);
  // A sun from behind casts the shadows of what the camera has passed onto the road ahead:
  // those are kept for the summer's shadow rays (they cannot be seen).
  const double behind = look_.vary_sun_and_road ? 15.0 : 1.0;
  auto keep = [&](const Eigen::Vector3d& centre, double radius) {
    const Eigen::Vector3d d = centre - v.origin;
    return d.norm() - radius < 160.0 && d.dot(forward) > -radius - behind;
  };
  for (const Box& b : boxes_) {
    if (keep(b.centre, b.half.norm())) {
      v.boxes.push_back(b);
      v.box_radius.push_back(b.half.norm());
      v.box_moving.push_back(false);
    }
  }
  for (size_t i = 0; i < cars_.size(); ++i) {
    const Box b = CarAt(i, frame);
    if (keep(b.centre, b.half.norm())) {
      v.boxes.push_back(b);
      v.box_radius.push_back(b.half.norm());
      v.box_moving.push_back(true);
    }
  }
  for (const Cylinder& c : cylinders_) {
    const Eigen::Vector3d centre(c.x, 0.5 * (c.y_top + c.y_bottom), c.z);
    if (keep(centre, 0.5 * (c.y_bottom - c.y_top) + c.radius)) v.cylinders.push_back(c);
  }
  for (const Sphere& s : spheres_) {
    if (keep(s.centre, s.radius)) v.spheres.push_back(s);
  }
  return v;
}

Eigen::Vector3f StreetWorld::Sky(const Eigen::Vector3d& direction) const {
  const Eigen::Vector3d d = direction.normalized();
  const double up = std::max(-d.y(), 0.0);
  Vec3f c = Mix(look_.horizon, look_.zenith, static_cast<float>(std::sqrt(up)));
  // Clouds on a virtual plane far above: a function of direction only.
  const double k = 1.0 / (up + 0.08);
  const float cloud =
      SmoothStep(0.05, 0.35, FractalNoise(d.x() * k, d.z() * k, 2.0, 4, 0.01, seed_ + 99) + 0.1);
  return Mix(c, Vec3f(0.95f, 0.95f, 0.96f), look_.cloud * cloud);
}

bool StreetWorld::Occluded(const View& view, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& d) const {
  double t = 0.0;
  int axis = 0;
  Eigen::Vector3d local;
  const double d2 = d.squaredNorm();
  // A box or sphere the ray passes clear of (by its bounding sphere), or that lies behind the
  // point, cannot block it: the cheap tests first, as in Trace.
  const auto clear = [&](const Eigen::Vector3d& centre, double r) {
    const Approach a = ClosestApproach(centre, r, p, d, d2);
    return a.along < -r / std::sqrt(d2) || a.misses;
  };
  for (size_t i = 0; i < view.boxes.size(); ++i) {
    if (clear(view.boxes[i].centre, view.box_radius[i])) continue;
    if (IntersectBox(view.boxes[i], p, d, &t, &axis, &local) && t > 1e-6) return true;
  }
  for (const Cylinder& c : view.cylinders)
    if (IntersectCylinder(c, p, d, &t) && t > 1e-6) return true;
  for (const Sphere& s : view.spheres) {
    if (clear(s.centre, s.radius)) continue;
    if (!IntersectSphere(s, p, d, &t) || t <= 1e-6) continue;
    if (!look_.dappled || !LeafGap(s, p + t * d)) return true;
  }
  return false;
}

bool StreetWorld::LeafGap(const Sphere& crown, const Eigen::Vector3d& q) const {
  // Two noises of leaf clumps (coarsest periods 0.9 and 0.7 m) fixed on the crown, so the
  // gaps are the same in every frame; where their sum is low the sun gets through.
  const uint64_t seed = seed_ * 131 + crown.id + 29;
  const float clumps =
      FractalNoise(q.x(), q.z(), 0.9, 3, 0.0, seed) +
      FractalNoise(q.x() + 0.8 * q.y(), q.z() - 0.6 * q.y(), 0.7, 3, 0.0, seed + 1);
  return clumps < -0.12f;
}

float StreetWorld::Light(const View& view, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& normal) const {
  const double facing = std::max(0.0, normal.dot(look_.sun));
  if (facing > 0 && look_.shadows && Occluded(view, p + 1e-4 * normal, look_.sun)) {
    return static_cast<float>(look_.ambient);
  }
  return static_cast<float>(look_.ambient + look_.direct * facing);
}

RayHit StreetWorld::Trace(const View& view, const Eigen::Vector3d& d,
                          double footprint_per_t) const {
  RayHit hit;
  double best = std::numeric_limits<double>::infinity();
  enum class Kind { kNone, kGround, kBox, kCylinder, kSphere } kind = Kind::kNone;
  size_t index = 0;
  int axis = 0;
  Eigen::Vector3d local;
  const Eigen::Vector3d& o = view.origin;
  if (d.y() > 1e-12) {
    const double t = (ground_y_ - o.y()) / d.y();
    if (t > kEps) {
      best = t;
      kind = Kind::kGround;
    }
  }
  const double d2 = d.squaredNorm();
  for (size_t i = 0; i < view.boxes.size(); ++i) {
    // Bounding sphere: skip boxes the ray passes clear of, or that lie beyond the best hit.
    const double r = view.box_radius[i];
    const Approach a = ClosestApproach(view.boxes[i].centre, r, o, d, d2);
    if (a.misses || a.along - r / std::sqrt(d2) > best) continue;
    double t = 0.0;
    int ax = 0;
    Eigen::Vector3d l;
    if (IntersectBox(view.boxes[i], o, d, &t, &ax, &l) && t < best) {
      best = t;
      kind = Kind::kBox;
      index = i;
      axis = ax;
      local = l;
    }
  }
  // The nearest of the cylinders, then of the spheres.
  const auto nearest = [&](const auto& shapes, const auto& intersect, Kind shape_kind) {
    for (size_t i = 0; i < shapes.size(); ++i) {
      double t = 0.0;
      if (intersect(shapes[i], o, d, &t) && t < best) {
        best = t;
        kind = shape_kind;
        index = i;
      }
    }
  };
  nearest(view.cylinders, IntersectCylinder, Kind::kCylinder);
  nearest(view.spheres, IntersectSphere, Kind::kSphere);
  if (kind == Kind::kNone) {
    hit.colour = Sky(d);
    return hit;
  }
  hit.sky = false;
  hit.t = best;
  const Eigen::Vector3d p = o + best * d;
  const double dn = d.norm();
  Eigen::Vector3d normal;
  if (kind == Kind::kGround) {
    normal = Eigen::Vector3d(0, -1, 0);
  } else if (kind == Kind::kBox) {
    const Box& b = view.boxes[index];
    Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
    n_local[axis] = local[axis] > 0 ? 1.0 : -1.0;
    normal = b.ToWorld(n_local);
    hit.moving = view.box_moving[index];
  } else if (kind == Kind::kCylinder) {
    const Cylinder& c = view.cylinders[index];
    normal = Eigen::Vector3d(p.x() - c.x, 0, p.z() - c.z).normalized();
  } else {
    normal = (p - view.spheres[index].centre).normalized();
  }
  const double cos_incidence = std::max(std::fabs(normal.dot(d)) / dn, 0.15);
  const double footprint = best * dn * footprint_per_t / cos_incidence;
  Vec3f albedo;
  if (kind == Kind::kGround) {
    albedo = ShadeGround(p, footprint);
  } else if (kind == Kind::kBox) {
    albedo = ShadeBox(view.boxes[index], local, axis, footprint);
  } else if (kind == Kind::kCylinder) {
    albedo = ShadeCylinder(view.cylinders[index], p, footprint);
  } else {
    const Sphere& sp = view.spheres[index];
    albedo = ShadeLeaves(p, sp.centre, sp.colour, sp.id, footprint);
  }
  if (look_.GradesAlbedo()) {
    const float grey = albedo.mean();
    albedo = (Vec3f::Constant(grey) + look_.saturation * (albedo - Vec3f::Constant(grey)))
                 .cwiseProduct(look_.tint);
  }
  hit.colour = albedo * Light(view, p, normal);
  return hit;
}

Eigen::Vector3f StreetWorld::ShadeGround(const Eigen::Vector3d& p, double fp) const {
  double s = 0.0, lat = 0.0;
  RoadCoordinates(p.x(), p.z(), &s, &lat);
  const double a = std::fabs(lat);
  const float large = FractalNoise(p.x(), p.z(), 6.0, 3, fp, seed_ + 1);
  if (a < kRoadHalfM) {
    const float grain = FractalNoise(p.x(), p.z(), 0.8, 5, fp, seed_ + 2);
    float g = road_base_ + 0.10f * large + 0.14f * grain;
    // Dashed centre line (3 m in 9 m), solid edge lines.
    const float dash =
        DetailWeight(9.0, fp) > 0.0f ? Band(Fract(s / 9.0) * 9.0 - 1.5, 1.5, fp) : 1.0f / 3.0f;
    const float centre = Band(lat, 0.07, fp) * dash;
    const float edge = Band(a - 3.35, 0.075, fp);
    const float paint = std::min(1.0f, centre + edge);
    g = g + (0.82f - g) * paint;
    return Vec3f(g, g, g * 1.02f);
  }
  if (a < kSidewalkOutM) {
    // Kerb, then 0.6 m paving tiles with darker joints.
    const float grain = FractalNoise(p.x(), p.z(), 0.5, 4, fp, seed_ + 3);
    float g = 0.55f + 0.08f * large + 0.10f * grain;
    if (a < kRoadHalfM + 0.25) return Vec3f::Constant(0.68f + 0.08f * grain);
    const double tu = Fract(s / 0.6) * 0.6, tv = Fract((a - kRoadHalfM) / 0.6) * 0.6;
    const float joint = std::max(Band(tu, 0.02, fp), Band(tv, 0.02, fp)) * DetailWeight(0.6, fp);
    g *= 1.0f - 0.35f * joint;
    return Vec3f(g, g * 0.98f, g * 0.94f);
  }
  // Grass and soil.
  const float grain = FractalNoise(p.x(), p.z(), 1.0, 5, fp, seed_ + 4);
  const float patch = SmoothStep(-0.15, 0.15, large);
  const Vec3f grass(0.24f, 0.36f, 0.14f), soil(0.42f, 0.34f, 0.22f);
  return Mix(grass, soil, patch) * (1.0f + 0.6f * grain);
}

Eigen::Vector3f StreetWorld::ShadeBox(const Box& b, const Eigen::Vector3d& local, int axis,
                                      double fp) const {
  // Facade coordinates: u along the face, v height above the box's bottom.
  const double v = b.half.y() - local.y();
  const double u = axis == 0 ? local.z() + b.half.z() : local.x() + b.half.x();
  const uint64_t seed = seed_ * 131 + b.id;
  const float large = FractalNoise(u, v, 3.0, 3, fp, seed);
  const float grain = FractalNoise(u, v, 0.4, 4, fp, seed + 1);
  const Vec3f& base = b.colour;
  switch (b.material) {
    case Material::kBrick:
    case Material::kPlaster: {
      if (axis == 1) return base * (0.7f + 0.2f * large);  // roof
      Vec3f wall;
      if (b.material == Material::kBrick) {
        const double bw = 0.24, bh = 0.075, mortar = 0.012;
        const double row = std::floor(v / bh);
        const double uu = u + (static_cast<int64_t>(row) % 2 == 0 ? 0.0 : 0.5 * bw);
        const double col = std::floor(uu / bw);
        const double du = std::min(Fract(uu / bw), 1.0 - Fract(uu / bw)) * bw;
        const double dv = std::min(Fract(v / bh), 1.0 - Fract(v / bh)) * bh;
        const float detail = DetailWeight(bh, fp);
        const float joint =
            1.0f - SmoothStep(0.5 * mortar - 0.5 * std::max(fp, 0.002),
                              0.5 * mortar + 0.5 * std::max(fp, 0.002), std::min(du, dv));
        const float vary =
            0.22f * (Hash01(static_cast<int64_t>(col), static_cast<int64_t>(row), seed) - 0.5f);
        const Vec3f brick = base * (1.0f + detail * vary);
        const Vec3f mortar_c(0.75f, 0.73f, 0.68f);
        const float mortar_share = static_cast<float>(mortar / bh + mortar / bw);
        const Vec3f mean = Mix(base, mortar_c, mortar_share);
        wall = Mix(mean, Mix(brick, mortar_c, joint), detail);
        wall *= 1.0f + 0.25f * large + 0.2f * grain;
      } else {
        wall = base * (1.0f + 0.35f * large + 0.25f * grain);
      }
      const WindowSample w = Windows(u, v, 2.0 * b.half.y(), fp);
      wall = Mix(wall, Vec3f(0.85f, 0.84f, 0.80f), w.frame);
      return Mix(wall, Glass(u, v, fp, seed + 2), w.glass);
    }
    case Material::kConcrete: {
      const float panel = Band(Fract(u / 2.0) * 2.0 - 1.0, 0.98, fp);  // joints every 2 m
      return base * (1.0f + 0.3f * large + 0.3f * grain) * (0.75f + 0.25f * panel);
    }
    case Material::kCrate: {
      const float plank = Band(Fract(v / 0.15) * 0.15 - 0.075, 0.068, fp);
      return base * (1.0f + 0.4f * grain) * (0.7f + 0.3f * plank);
    }
    case Material::kCarBody: {
      Vec3f c = base * (1.0f + 0.15f * large);
      if (axis != 1) {
        const float window =
            Band(v - 1.2, 0.2, fp) * Band(u - (axis == 0 ? b.half.z() : b.half.x()),
                                          (axis == 0 ? b.half.z() : b.half.x()) - 0.3, fp);
        const float tyre =
            1.0f - SmoothStep(0.3 - 0.5 * std::max(fp, 0.01), 0.3 + 0.5 * std::max(fp, 0.01), v);
        c = Mix(c, Vec3f(0.12f, 0.14f, 0.17f) * (1.0f + 0.5f * grain), window);
        c = Mix(c, Vec3f::Constant(0.07f), tyre);
      }
      return c;
    }
    case Material::kLeaves:
      return Leaves(u, v, base, seed, fp);
    case Material::kGround:
    case Material::kMetal:
      break;
  }
  return base;
}

Eigen::Vector3f StreetWorld::ShadeCylinder(const Cylinder& c, const Eigen::Vector3d& p,
                                           double fp) const {
  const double v = c.y_bottom - p.y();
  const double u = std::atan2(p.z() - c.z, p.x() - c.x) * c.radius;
  const float grain = FractalNoise(u * 4.0, v, 0.5, 4, fp, seed_ * 977 + c.id);
  const float band = Band(Fract(v / 1.2) * 1.2 - 0.6, 0.5, fp);
  return c.colour * (1.0f + 0.3f * grain) * (0.8f + 0.2f * band);
}

// Triplanar: the leaf texture on the three axis planes, weighted by the normal's components,
// so a crown has no seam and no pole.
Eigen::Vector3f StreetWorld::ShadeLeaves(const Eigen::Vector3d& p, const Eigen::Vector3d& centre,
                                         const Eigen::Vector3f& base, uint32_t id,
                                         double fp) const {
  const Eigen::Vector3d w = (p - centre).normalized().cwiseAbs();
  const uint64_t seed = seed_ * 131 + id;
  const Vec3f c = static_cast<float>(w.x()) * Leaves(p.z(), p.y(), base, seed, fp) +
                  static_cast<float>(w.z()) * Leaves(p.x(), p.y(), base, seed + 7, fp) +
                  static_cast<float>(w.y()) * Leaves(p.x(), p.z(), base, seed + 13, fp);
  return c / static_cast<float>(w.sum());
}

}  // namespace devo::synth
