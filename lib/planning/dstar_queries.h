// Queries of the D*+ grid that the navigator makes around a start or a goal: the nearest passable
// cell (a start too close to a wall, a goal near rock or an unseen surface) and whether a point's
// voxel is known free.
#pragma once

#include <cmath>
#include <limits>

#include "core/geometry.h"
#include "planning/dstar_plus.h"

namespace cb::planning {

// Whether the voxel at p is in the tree and free.
inline bool KnownFree(const octomap::OcTree& tree, const Vec3& p) {
  const octomap::OcTreeNode* n = tree.search(p.x(), p.y(), p.z());
  return n != nullptr && !tree.isNodeOccupied(n);
}

// The nearest passable cell centre within `radius_m` of p (searched on the planner's grid, nearest
// first, ties in a fixed order); false when there is none. For a start: D*+ refuses to plan from a
// cell within the vehicle radius of an occupied cell, which happens after a scan reveals a wall
// close by, so the path is planned from that cell and flown to it first. For a goal near rock or
// an unseen surface (path_planner.unseen_surfaces), the path leads there instead; with `known`
// (the map's octree) the cell must also be known free there and lie out of every unseen surface's
// clearance ball (DStarPlus::NearUnseenSurface): an unknown cell is passable for D*+, and without
// `known` a shifted goal can land one cell down, in the unknown space under the floor.
inline bool NearestPassableCell(const DStarPlus& dsp, const Vec3& p, double radius_m, Vec3* escape,
                                const octomap::OcTree* known = nullptr) {
  const double res = dsp.resolution_m();
  const int n = static_cast<int>(std::ceil(radius_m / res));
  double best = std::numeric_limits<double>::infinity();
  for (int dz = -n; dz <= n; ++dz)
    for (int dy = -n; dy <= n; ++dy)
      for (int dx = -n; dx <= n; ++dx) {
        const Vec3 q = p + res * Vec3(dx, dy, dz);
        const double d = (q - p).norm();
        if (d > radius_m || d >= best) continue;
        // Only the target must be passable: the segment starts in an impassable cell by definition.
        if (std::isfinite(dsp.CellCostAt(q)) &&
            (known == nullptr || (KnownFree(*known, q) && !dsp.NearUnseenSurface(q)))) {
          best = d;
          *escape = q;
        }
      }
  return std::isfinite(best);
}

}  // namespace cb::planning
