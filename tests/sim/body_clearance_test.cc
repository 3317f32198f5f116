// mission.safety = body_clearance (sim/body_clearance.h): the points the controller keeps the body
// clear of, against a map whose free, occupied and unknown voxels are known by construction (one
// ray along x), with the expected points worked out by hand from the voxel boxes.
#include "sim/body_clearance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mapping/occupancy_map.h"

namespace cb::sim {
namespace {

mapping::MapOptions CorridorOptions() {
  mapping::MapOptions o;
  o.resolution_m = 0.5;
  o.insert_range_m = 5.0;
  return o;
}

PointScan Rays(const Vec3& origin, const std::vector<Vec3>& ends, uint8_t hit) {
  PointScan s;
  s.T_world_sensor.translation() = origin;
  s.max_range_m = 30.0f;
  for (const Vec3& e : ends) {
    s.points_world.push_back(e.cast<float>());
    s.points_sensor.push_back((e - origin).cast<float>());
    s.hit.push_back(hit);
  }
  return s;
}

bool Has(const std::vector<Vec3>& points, const Vec3& q) {
  return std::any_of(points.begin(), points.end(), [&](const Vec3& p) { return (p - q).norm() < 1e-6; });
}

// One ray from (0.1, 0.1, 0.1) along x ending on rock at x = 3.1: the voxels x 0..3, y 0..0.5,
// z 0..0.5 are free, the voxel x 3.0..3.5 occupied, everything else unknown.
struct Corridor {
  mapping::OccupancyMap map{CorridorOptions()};
  Corridor() { map.Integrate(Rays(Vec3(0.1, 0.1, 0.1), {Vec3(3.1, 0.1, 0.1)}, PointScan::kReturn)); }
};

TEST(BodyClearance, OccupiedVoxelsAsTheirCentres) {
  Corridor c;
  ASSERT_EQ(c.map.State(Vec3(3.25, 0.25, 0.25)), mapping::VoxelState::kOccupied);
  const Vec3 p(2.2, 0.25, 0.25);
  const std::vector<ClearanceBox> boxes = GatherClearanceBoxes(c.map, p, 3.0, 1.9);
  BodyClearance body({});
  std::vector<Vec3> points;
  body.Points(p, boxes, &points);
  EXPECT_TRUE(Has(points, Vec3(3.25, 0.25, 0.25)));
  EXPECT_FALSE(Has(points, Vec3(3.0, 0.25, 0.25)));
}

TEST(BodyClearance, NearestUnseenSpaceAboveAndBelow) {
  Corridor c;
  BodyClearance::Options o;  // reach 1.4 m, +-15 deg
  BodyClearance body(o);
  for (const Vec3& p : {Vec3(1.2, 0.25, 0.25), Vec3(1.2, 0.1, 0.4), Vec3(0.3, 0.45, 0.05)}) {
    const std::vector<ClearanceBox> boxes = GatherClearanceBoxes(c.map, p, 3.0, 1.9);
    std::vector<Vec3> points;
    body.Points(p, boxes, &points);
    // The unknown points are those whose nudge away from p lands in an unknown voxel.
    std::vector<Vec3> unknown;
    for (const Vec3& q : points)
      if (c.map.State(q + 1e-6 * (q - p).normalized()) == mapping::VoxelState::kUnknown) unknown.push_back(q);
    // The free row (x 0..3, y 0..0.5, z 0..0.5) has unknown space right over and under it: the
    // nearest points are the faces z = 0.5 and z = 0 straight above and below p (elevation 90 deg).
    ASSERT_EQ(unknown.size(), 2u) << p.transpose();
    EXPECT_TRUE(Has(unknown, Vec3(p.x(), p.y(), 0.5))) << p.transpose();
    EXPECT_TRUE(Has(unknown, Vec3(p.x(), p.y(), 0.0))) << p.transpose();
  }
  // Beside the row at the same height the unknown space is in the sensor's view: a vehicle whose
  // nearest unknown face is sideways (y = 0.5, 0.05 m away) and above it (0.25 m) gets the one above.
  EXPECT_FALSE(body.Blind(Vec3(1.2, 0.45, 0.25), Vec3(1.2, 0.5, 0.25)));
  EXPECT_TRUE(body.Blind(Vec3(1.2, 0.45, 0.25), Vec3(1.2, 0.45, 0.5)));
  // 0.25 m up at 0.8 m ahead is 17.4 deg (blind), at 1.3 m 10.9 deg (seen).
  EXPECT_TRUE(body.Blind(Vec3(1.2, 0.25, 0.25), Vec3(2.0, 0.25, 0.5)));
  EXPECT_FALSE(body.Blind(Vec3(1.2, 0.25, 0.25), Vec3(2.5, 0.25, 0.5)));
}

TEST(BodyClearance, ReturnsInAnOccupiedVoxelAreLeftToItsBox) {
  Corridor c;
  BodyClearance body({});
  const Vec3 p(2.2, 0.25, 0.25);
  // One return in the occupied voxel x 3.0..3.5, one in the free voxel x 2.5..3.0 (rock the map
  // calls free).
  body.AddScan(Rays(p, {Vec3(3.2, 0.3, 0.3), Vec3(2.9, 0.3, 0.3)}, PointScan::kReturn), p);
  std::vector<Vec3> points;
  body.Points(p, GatherClearanceBoxes(c.map, p, 3.0, 1.9), &points);
  EXPECT_FALSE(Has(points, Vec3(3.2f, 0.3f, 0.3f).cast<double>()));
  EXPECT_TRUE(Has(points, Vec3(2.9f, 0.3f, 0.3f).cast<double>()));
}

TEST(BodyClearance, ReturnsNearTheVehicleOnePerVoxelForTenScans) {
  BodyClearance body({});
  const Vec3 p(0.25, 0.25, 0.25);
  // Two returns in the voxel x 1..1.5 (the nearer is kept), one in the next, one out of reach.
  const PointScan scan =
      Rays(p, {Vec3(1.4, 0.3, 0.3), Vec3(1.1, 0.3, 0.3), Vec3(1.6, 0.3, 0.3), Vec3(3.0, 0.3, 0.3)}, PointScan::kReturn);
  body.AddScan(scan, p);
  std::vector<Vec3> points;
  body.Points(p, {}, &points);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_TRUE(Has(points, Vec3(1.1f, 0.3f, 0.3f).cast<double>()));
  EXPECT_TRUE(Has(points, Vec3(1.6f, 0.3f, 0.3f).cast<double>()));
  // The same voxels seen again by the next scans count once; still there while the vehicle no
  // longer sees them, for kReturnScans scans.
  body.AddScan(scan, p);
  body.Points(p, {}, &points);
  EXPECT_EQ(points.size(), 2u);
  const PointScan empty = Rays(p, {}, PointScan::kReturn);
  for (int i = 2; i < BodyClearance::kReturnScans; ++i) body.AddScan(empty, p);
  body.Points(p, {}, &points);
  EXPECT_EQ(points.size(), 2u);
  body.AddScan(empty, p);
  body.Points(p, {}, &points);
  EXPECT_EQ(points.size(), 2u);  // the second scan's are still kept
  body.AddScan(empty, p);
  body.Points(p, {}, &points);
  EXPECT_TRUE(points.empty());
}

}  // namespace
}  // namespace cb::sim
