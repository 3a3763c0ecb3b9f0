// read_octomap against trees built here voxel by voxel: occupied, free and unknown voxels land where they were
// put, pruned (larger) leaves fill every voxel they cover, and bad files throw with the function's name.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "hpfvva/planner/octomap_io.hpp"

using namespace hpfvva;

namespace {
std::string temp_path(const char* name) { return std::string(::testing::TempDir()) + name; }

std::uint8_t state_at(const VoxelMap& m, double x, double y, double z) {
  const auto c = static_cast<std::int64_t>(std::floor((x - m.lower[0]) / m.resolution));
  const auto j = static_cast<std::int64_t>(std::floor((y - m.lower[1]) / m.resolution));
  const auto l = static_cast<std::int64_t>(std::floor((z - m.lower[2]) / m.resolution));
  return m.state[(l * m.rows + (m.rows - 1 - j)) * m.cols + c];
}
}  // namespace

TEST(OctoMap, VoxelsLandWhereTheyWerePut) {
  const double res = 0.1;
  octomap::OcTree tree(res);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> u(0, 19), v(0, 9);
  std::vector<std::array<int, 4>> put;  // i, j, k, occupied
  for (int t = 0; t < 400; ++t) {
    const int i = u(rng), j = u(rng), k = v(rng), occ = t % 3 == 0;
    tree.updateNode(octomap::point3d((i + 0.5) * res, (j + 0.5) * res, (k + 0.5) * res), occ != 0);
  }
  // a solid 4 x 4 x 4 block of occupied voxels, which pruning turns into one leaf of 0.4
  for (int i = 24; i < 28; ++i)
    for (int j = 24; j < 28; ++j)
      for (int k = 0; k < 4; ++k)
        tree.updateNode(octomap::point3d((i + 0.5) * res, (j + 0.5) * res, (k + 0.5) * res), true);
  tree.prune();
  const std::string file = temp_path("hpfvva_test.bt");
  ASSERT_TRUE(tree.writeBinary(file));
  const VoxelMap m = read_octomap(file, 100000000);
  EXPECT_DOUBLE_EQ(m.resolution, res);
  std::int64_t checked = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const auto c = it.getCoordinate();
    const double half = 0.5 * it.getSize() - 0.5 * res;
    // every finest voxel inside this leaf
    for (double x = c.x() - half; x <= c.x() + half + 1e-9; x += res)
      for (double y = c.y() - half; y <= c.y() + half + 1e-9; y += res)
        for (double z = c.z() - half; z <= c.z() + half + 1e-9; z += res) {
          const bool occ = tree.isNodeOccupied(*it);
          ASSERT_EQ(state_at(m, x, y, z), occ ? VoxelMap::kOccupied : VoxelMap::kFree) << x << " " << y << " " << z;
          ++checked;
        }
  }
  EXPECT_GE(checked, 64);
  std::int64_t known = 0;
  for (auto s : m.state) known += s != VoxelMap::kUnknown;
  EXPECT_EQ(known, checked);  // and nothing else is known
  // a point in the box where no voxel was put is unknown
  if (!tree.search(octomap::point3d(2.75, 0.05, 0.95))) EXPECT_EQ(state_at(m, 2.75, 0.05, 0.95), VoxelMap::kUnknown);
  std::remove(file.c_str());
}

TEST(OctoMap, BadFilesThrowNamingTheFunction) {
  const std::string text = temp_path("hpfvva_not.bt");
  std::ofstream(text) << "hello\n";
  try {
    read_octomap(text, 1000);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("read_octomap: "), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not an OctoMap file"), std::string::npos);
  }
  EXPECT_THROW(read_octomap(temp_path("hpfvva_missing.bt"), 1000), std::runtime_error);
  octomap::OcTree tree(0.05);
  for (int i = 0; i < 50; ++i) tree.updateNode(octomap::point3d(i * 0.05f, 0, 0), true);
  const std::string big = temp_path("hpfvva_big.bt");
  ASSERT_TRUE(tree.writeBinary(big));
  EXPECT_THROW(read_octomap(big, 10), std::length_error);  // 50 voxels, more than 10
  std::remove(text.c_str());
  std::remove(big.c_str());
}

// An .ot file (OctoMap's full format, read through AbstractOcTree) holds the same tree as its .bt: the same
// voxels, for an OcTree and for a ColorOcTree.
TEST(OctoMap, FullOtFilesReadAsTheirBinaryTrees) {
  const double res = 0.1;
  octomap::OcTree tree(res);
  octomap::ColorOcTree color(res);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(0, 15);
  for (int t = 0; t < 300; ++t) {
    const octomap::point3d p((u(rng) + 0.5) * res, (u(rng) + 0.5) * res, (u(rng) % 6 + 0.5) * res);
    tree.updateNode(p, t % 4 == 0);
    color.updateNode(p, t % 4 == 0);
  }
  const std::string bt = temp_path("hpfvva_same.bt"), ot = temp_path("hpfvva_same.ot"),
                    cot = temp_path("hpfvva_color.ot");
  ASSERT_TRUE(tree.writeBinary(bt));
  ASSERT_TRUE(tree.write(ot));
  ASSERT_TRUE(color.write(cot));
  const VoxelMap a = read_octomap(bt, 100000000), b = read_octomap(ot, 100000000), c = read_octomap(cot, 100000000);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.state, c.state);
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_EQ(a.layers, c.layers);
  EXPECT_DOUBLE_EQ(a.lower[2], c.lower[2]);
  std::int64_t occupied = 0;
  for (auto s : b.state) occupied += s == VoxelMap::kOccupied;
  EXPECT_GT(occupied, 0);
  std::remove(bt.c_str());
  std::remove(ot.c_str());
  std::remove(cot.c_str());
}
