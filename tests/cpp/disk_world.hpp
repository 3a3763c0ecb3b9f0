// A world shared by the controller and wind tests: a 6 x 4 room at 0.1 with a disk of radius 0.8 just off its
// centre line, planned by eq. (1) from (0.5, 2) to a goal of radius 0.2 at (5.5, 2).
#pragma once
#include <memory>

#include "hpfvva/planner/planner.hpp"

inline hpfvva::PlanResult plan_disk_world() {
  using namespace hpfvva;
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 4, 0}, 0.1);
  st.obstacles = {std::make_shared<SphereShape>(2, Vec3{3.0, 2.05, 0}, 0.8)};
  st.start = {0.5, 2.0, 0};
  st.goal = {5.5, 2.0, 0};
  st.goal_radius = 0.2;
  return plan(st);
}
