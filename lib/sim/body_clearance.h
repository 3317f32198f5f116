// mission.safety = body_clearance: what the vehicle's body keeps clear of at every control step and
// along the controller's predicted trajectory. The project's own rule (the REF paper hands the D*+
// path and the occupied voxels to its NMPC as they are); docs/safety.md states it.
//
// The controller's potential field repels the body from points, so the rule is a set of points,
// rebuilt at every control step from where the vehicle is then:
//  - the occupied voxels near the vehicle, as their centres (leaves of any size, pruned ones
//    included). Their true extent is the path planner's to keep (D*+'s box-to-box clearance): a
//    point on each box's face nearest the vehicle gathers a wall's voxels into a cluster at the
//    vehicle's foot point, and the field then pushes the predicted positions along the wall, away
//    from the cluster, instead of off the wall;
//  - the unseen space within the body's reach in the directions the sensor cannot see: of the
//    unknown voxels on the boundary of the known free space (an unknown voxel with a free
//    6-neighbour) whose nearest box point lies within the repulsion's reach and outside the
//    sensor's vertical field of view seen from the vehicle, the nearest point above the vehicle and
//    the nearest below (one point each, so a wide unseen ceiling pushes like one obstacle, not like
//    as many as it has voxels in reach). A VLP-16 sees +-15 deg, so
//    the space right above and below the body is never in view from close by: a ceiling there is
//    unknown with no mapped rock beside it, and the occupied voxels give the field nothing to push
//    the body down with. With these points the body may not rise or sink into space the sensor has
//    not seen: its vertical motion is bounded by the known free column above and below it, and a
//    climb goes on only as far as the scans from further back have carved that column free. Only
//    the controller keeps clear of them; the path planner does not, because a path cut at every
//    unknown voxel in the body's reach stops the vehicle near its start (the space straight above a
//    hovering vehicle is never seen from close by, yet flying on level sees it from behind);
//  - the latest raw returns near the vehicle: the LiDAR returns of the last kReturnScans scans
//    within the reach, one per voxel over all those scans (the one nearest the vehicle), except
//    those in an occupied voxel (its box's nearest point is in the set already). They are rock as measured, in
//    voxels the map may call free (a floor grazed by rays from afar), and they reach the controller
//    at the scan, before the map update that marks their voxels.
// What the vehicle does when it cannot keep clear: the barrier holds it where it is (its linear
// continuation below controller.apf.epsilon_m keeps pushing the body out), the path it was given ends
// at the edge of the known space (mission.known_space_only), and the navigator's blind-edge rules
// wait there, fly back along the trail to a point with a clear path, or give the goal up.
#pragma once

#include <deque>
#include <vector>

#include "core/geometry.h"
#include "core/point_scan.h"
#include "mapping/occupancy_map.h"

namespace cb::sim {

/// A box the body keeps clear of: an occupied leaf, or an unknown voxel on the free space's boundary.
struct ClearanceBox {
  Vec3 centre = Vec3::Zero();
  double half_m = 0.0;  // half its edge
  bool unknown = false;
};

/// The boxes around p (the vehicle at a scan), from the map after that scan's update: the occupied
/// leaves overlapping the cube of half-edge `occupied_half_edge_m`, and the unknown voxels with a
/// free 6-neighbour whose centres lie in the cube of half-edge `unknown_half_edge_m`.
std::vector<ClearanceBox> GatherClearanceBoxes(const mapping::OccupancyMap& map, const Vec3& p,
                                               double occupied_half_edge_m, double unknown_half_edge_m);

class BodyClearance {
 public:
  // Scans whose returns stay in the set (1 s at the VLP-16's 10 Hz): rock does not move, and a
  // return the sensor no longer sees (the floor below the body) is still rock.
  static constexpr int kReturnScans = 10;

  struct Options {
    double reach_m = 1.4;  // the repulsion's reach from the centre: radius + margin + influence (m)
    double resolution_m = 0.5;
    double vertical_half_fov_rad = 0.2617993877991494;
    bool unseen_space = true;  // mission.safety_unseen_space: the unknown points above and below
  };
  explicit BodyClearance(const Options& options) : options_(options) {}

  /// Keeps the returns of `scan` within reach_m + kSlackM of p, one per voxel (the nearest to p).
  void AddScan(const PointScan& scan, const Vec3& p);

  /// The points for a vehicle at p: the centre of each occupied box (the NMPC filters them by its
  /// own reach), the nearest point above and below p of the unknown boxes in reach and in
  /// the sensor's blind cone, and the kept returns within reach outside the occupied boxes, one per
  /// voxel.
  void Points(const Vec3& p, const std::vector<ClearanceBox>& boxes, std::vector<Vec3>* out) const;

  /// Whether the point q, seen from p, lies outside the sensor's vertical field of view.
  bool Blind(const Vec3& p, const Vec3& q) const;

  // The vehicle moves between a scan and the control steps that use it (0.15 m at 1.5 m/s and
  // 10 Hz); what is gathered at the scan reaches this much further (m).
  static constexpr double kSlackM = 0.5;

 private:
  Options options_;
  std::deque<std::vector<Vec3>> returns_;  // newest last
};

}  // namespace cb::sim
