// A test problem shared by the solver tests: the whole outer boundary Dirichlet with V = x, whose harmonic
// solution is V = x itself.
#pragma once
#include <cstdint>
#include <vector>

#include "hpfvva/planner/grid.hpp"

struct BoundaryProblem {
  std::vector<std::uint8_t> dirichlet;
  std::vector<double> values;
};

inline BoundaryProblem boundary_x(const hpfvva::Grid& g) {
  BoundaryProblem p{std::vector<std::uint8_t>(g.size(), 0), std::vector<double>(g.size(), 0.0)};
  for (std::int64_t i = 0; i < g.size(); ++i)
    if (g.on_boundary(i)) {
      p.dirichlet[i] = 1;
      p.values[i] = g.node(i)[0];
    }
  return p;
}
