#include "hpfvva/planner/octomap_io.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace hpfvva {
namespace {
// OctoMap reports read errors through the C stream `stderr` (OCTOMAP_ERROR: fprintf) and through std::cerr
// (OCTOMAP_ERROR_STR). For the duration of a read both are pointed at a buffer of this object, so that they reach
// the caller inside the exception. File descriptor 2 itself is never touched: Python's own messages (the one line
// of an interrupt, faulthandler's stack dump on SIGUSR1) still reach the terminal and never the map's errors.
class CaptureStderr {
 public:
  CaptureStderr() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (file_) {
      saved_file_ = stderr;
      stderr = file_;  // glibc's stderr is a plain variable: libraries' fprintf(stderr) read it at each call
    }
    saved_buf_ = std::cerr.rdbuf(buffer_.rdbuf());
  }
  ~CaptureStderr() {
    restore();
    if (file_) std::fclose(file_);
  }
  CaptureStderr(const CaptureStderr&) = delete;
  CaptureStderr& operator=(const CaptureStderr&) = delete;
  // What was written, on one line, without OctoMap's progress messages.
  std::string text() {
    restore();
    std::string all = buffer_.str(), line, out;
    if (file_) {
      std::rewind(file_);
      char buf[4096];
      std::size_t got;
      while ((got = std::fread(buf, 1, sizeof buf, file_)) > 0) all.append(buf, got);
    }
    std::istringstream lines(all);
    while (std::getline(lines, line)) {
      if (line.empty() || line.rfind("Reading ", 0) == 0) continue;
      out += (out.empty() ? "" : "; ") + line;
    }
    return out;
  }

 private:
  void restore() {
    if (restored_) return;
    restored_ = true;
    std::cerr.rdbuf(saved_buf_);
    if (saved_file_) {
      std::fflush(file_);
      stderr = saved_file_;
    }
  }
  std::FILE* file_ = nullptr;
  std::FILE* saved_file_ = nullptr;
  std::ostringstream buffer_;
  std::streambuf* saved_buf_ = nullptr;
  bool restored_ = false;
};

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("read_octomap: " + path + ": " + problem);
}
}  // namespace

// The tree's leaves onto the finest voxels of its bounding box (the box snapped to multiples of the resolution).
template <class Tree>
VoxelMap voxels_of(const Tree& tree, const std::string& path, std::int64_t max_voxels) {
  if (tree.size() == 0) fail(path, "the tree has no nodes");
  VoxelMap map;
  map.resolution = tree.getResolution();
  if (!(map.resolution > 0.0) || !std::isfinite(map.resolution)) fail(path, "the tree's resolution is not positive");
  double x0, y0, z0, x1, y1, z1;
  const_cast<Tree&>(tree).getMetricMin(x0, y0, z0);
  const_cast<Tree&>(tree).getMetricMax(x1, y1, z1);
  const double r = map.resolution;
  // Leaf boundaries lie on multiples of the resolution: snap the box to them.
  const double lo[3] = {std::round(x0 / r) * r, std::round(y0 / r) * r, std::round(z0 / r) * r};
  const double hi[3] = {std::round(x1 / r) * r, std::round(y1 / r) * r, std::round(z1 / r) * r};
  std::int64_t n[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = static_cast<std::int64_t>(std::llround((hi[k] - lo[k]) / r));
    if (n[k] < 1) fail(path, "the tree's bounding box is empty");
    map.lower[k] = lo[k];
    map.upper[k] = lo[k] + n[k] * r;
  }
  map.cols = n[0];
  map.rows = n[1];
  map.layers = n[2];
  if (static_cast<double>(n[0]) * n[1] * n[2] > static_cast<double>(max_voxels)) {
    std::ostringstream msg;
    msg << "read_octomap: " << path << ": " << n[0] << " x " << n[1] << " x " << n[2] << " voxels at its resolution "
        << r << ", more than the " << max_voxels << " this tool reads";
    throw std::length_error(msg.str());
  }
  map.state.assign(n[0] * n[1] * n[2], VoxelMap::kUnknown);
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const bool occ = tree.isNodeOccupied(*it);
    (occ ? map.occupied_leaves : map.free_leaves) += 1;
    const double half = 0.5 * it.getSize();
    const octomap::point3d c = it.getCoordinate();
    std::int64_t a[3], b[3];
    const double cc[3] = {c.x(), c.y(), c.z()};
    for (int k = 0; k < 3; ++k) {
      a[k] = std::max<std::int64_t>(0, std::llround((cc[k] - half - lo[k]) / r));
      b[k] = std::min<std::int64_t>(n[k], std::llround((cc[k] + half - lo[k]) / r));
    }
    const std::uint8_t value = occ ? VoxelMap::kOccupied : VoxelMap::kFree;
    for (std::int64_t l = a[2]; l < b[2]; ++l)
      for (std::int64_t j = a[1]; j < b[1]; ++j) {
        const std::int64_t row = n[1] - 1 - j;  // row 0 at the top (y = upper)
        std::uint8_t* line = map.state.data() + (l * n[1] + row) * n[0];
        for (std::int64_t i = a[0]; i < b[0]; ++i) line[i] = value;
      }
  }
  return map;
}

VoxelMap read_octomap(const std::string& path, std::int64_t max_voxels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  std::string first;
  std::getline(in, first);
  in.seekg(0);
  if (first.rfind("# Octomap OcTree binary file", 0) == 0) {  // .bt: occupancy bits only
    octomap::OcTree tree(0.1);  // the file sets the resolution
    CaptureStderr capture;
    const bool ok = tree.readBinary(in);
    const std::string why = capture.text();
    if (!ok || !why.empty())
      fail(path, "OctoMap could not read the tree" + (why.empty() ? std::string() : " (" + why + ")"));
    return voxels_of(tree, path, max_voxels);
  }
  if (first.rfind("# Octomap OcTree file", 0) == 0) {  // .ot: any tree type, through AbstractOcTree
    std::unique_ptr<octomap::AbstractOcTree> tree;
    std::string why;
    {
      CaptureStderr capture;
      tree.reset(octomap::AbstractOcTree::read(in));
      why = capture.text();
    }
    if (!tree) fail(path, "OctoMap could not read the tree" + (why.empty() ? std::string() : " (" + why + ")"));
    if (const auto* t = dynamic_cast<const octomap::OcTree*>(tree.get())) return voxels_of(*t, path, max_voxels);
    if (const auto* t = dynamic_cast<const octomap::ColorOcTree*>(tree.get())) return voxels_of(*t, path, max_voxels);
    fail(path, "a tree of type " + tree->getTreeType() + ": read are OcTree and ColorOcTree (occupancy trees)");
  }
  fail(path, "not an OctoMap file: its first line is neither '# Octomap OcTree binary file' (.bt) nor '# Octomap "
             "OcTree file' (.ot)");
}

}  // namespace hpfvva
