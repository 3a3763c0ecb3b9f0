// Obstacle geometry as given in the scenario (not its rasterization): signed distances.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "hpfvva/planner/grid.hpp"

namespace hpfvva {

struct Bounds {
  Vec3 lo, hi;
};

class Shape {
 public:
  virtual ~Shape() = default;
  // Signed Euclidean distance to the shape: negative inside, positive outside (over the first dims axes).
  virtual double signed_distance(const Vec3& p) const = 0;
  virtual Bounds bounds() const = 0;
  virtual std::string kind() const = 0;
  int dims = 2;
};

class BoxShape : public Shape {
 public:
  BoxShape(int dims, const Vec3& min, const Vec3& max);
  double signed_distance(const Vec3& p) const override;
  Bounds bounds() const override { return {min_, max_}; }
  std::string kind() const override { return "box"; }
  Vec3 min_, max_;
};

class SphereShape : public Shape {  // a disk when dims == 2
 public:
  SphereShape(int dims, const Vec3& center, double radius);
  double signed_distance(const Vec3& p) const override;
  Bounds bounds() const override;
  std::string kind() const override { return "sphere"; }
  Vec3 center_;
  double radius_;
};

class CylinderShape : public Shape {  // vertical, dims == 3
 public:
  CylinderShape(double cx, double cy, double radius, double z_min, double z_max);
  double signed_distance(const Vec3& p) const override;
  Bounds bounds() const override;
  std::string kind() const override { return "cylinder"; }
  double cx_, cy_, radius_, z_min_, z_max_;
};

// An occupancy map: occupied[(layer * rows + row) * cols + col], row 0 at y = y_max, layer 0 at z = z_min, spanning
// [x_min, x_max] x [y_min, y_max] (x [z_min, z_max] in 3-D). One layer: a 2-D map, in 3-D extruded between z_min
// and z_max; several layers (3-D only): a voxel map, [z_min, z_max] split into equal slabs. Each occupied cell is a
// closed box. `yaw` (one layer only) turns the map counterclockwise about (x_min, y_min), as a ROS map's origin
// yaw does: the extent and the cells are given in the map's own frame, and every test turns the point into it
// (an isometry: distances are exact).
class ImageShape : public Shape {
 public:
  ImageShape(int dims, std::int64_t rows, std::int64_t cols, std::vector<std::uint8_t> occupied, double x_min,
             double x_max, double y_min, double y_max, double z_min, double z_max, double yaw = 0.0)
      : ImageShape(dims, 1, rows, cols, std::move(occupied), x_min, x_max, y_min, y_max, z_min, z_max, yaw) {}
  ImageShape(int dims, std::int64_t layers, std::int64_t rows, std::int64_t cols, std::vector<std::uint8_t> occupied,
             double x_min, double x_max, double y_min, double y_max, double z_min, double z_max, double yaw = 0.0);
  double signed_distance(const Vec3& p) const override;
  Vec3 to_map(const Vec3& p) const;    // a world point in the map's frame
  Vec3 to_world(const Vec3& q) const;  // a map-frame point in the world
  Bounds world_bounds(const Bounds& b) const;  // the world box around a map-frame box turned by yaw
  Bounds bounds() const override;
  std::string kind() const override { return layers_ > 1 ? "voxels" : "image"; }
  bool occupied(std::int64_t l, std::int64_t r, std::int64_t c) const { return occ_[(l * rows_ + r) * cols_ + c] != 0; }
  Bounds cell_bounds(std::int64_t l, std::int64_t r, std::int64_t c) const;
  std::int64_t layers_, rows_, cols_;
  std::vector<std::uint8_t> occ_;
  double x_min_, x_max_, y_min_, y_max_, z_min_, z_max_, px_, py_, pz_;
  double yaw_ = 0.0, cos_ = 1.0, sin_ = 0.0;

 private:
  std::vector<double> center_dist_;  // Euclidean distance transform to occupied cell centres (world units)
};

using ShapeList = std::vector<std::shared_ptr<const Shape>>;

// min over shapes of the signed distance (+inf without shapes).
double signed_distance(const ShapeList& shapes, const Vec3& p);

// Node mask: 1 where a node lies within `inflation` of any shape (closed test: sd < inflation). Only the nodes of
// first-axis indices [first, last) are marked when a range is given (a rank's slab; last < 0: the whole grid).
std::vector<std::uint8_t> mark_nodes(const Grid& grid, const ShapeList& shapes, double inflation,
                                     std::int64_t first = 0, std::int64_t last = -1);

}  // namespace hpfvva
