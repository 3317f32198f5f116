// Oracle tests of the LiDAR and depth camera against geometry known exactly: ranges in a box room
// against analytic ray-plane distances, and in a tessellated sphere against brute-force
// Möller–Trumbore over every triangle and against the analytic sphere within the tessellation's
// sagitta bound. Tolerance: 1 mm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "sensor/scan_benchmark.h"
#include "sensor/sensor.h"
#include "test_meshes.h"
#include "world/world.h"

namespace cb::sensor {
namespace {

using testing::BoxExitDistance;
using testing::BoxMesh;
using testing::MakePose;

constexpr double kTolM = 1e-3;  // the 1 mm

std::unique_ptr<Sensor> Make(const world::EmbreeScene& scene, SensorOptions o, uint64_t seed = 7) {
  return MakeSensor(o, scene, seed);
}

SensorOptions Model(const std::string& model, double max_range_m = 30.0) {
  SensorOptions o;
  o.model = model;
  o.max_range_m = max_range_m;
  return o;
}

// World direction of ray i in double, for the oracles.
Vec3 WorldDir(const Sensor& s, const Iso3& T, size_t i) {
  return (T.linear() * s.pattern().directions_sensor[i].cast<double>()).normalized();
}

const Vec3 kLo(-4.0, -3.0, -2.0), kHi(6.0, 5.0, 2.5);

const Iso3 kPoses[] = {MakePose(0, 0, 0, 0, 0, 0), MakePose(1.5, -0.7, 0.4, 0.1, -0.2, 0.8),
                       MakePose(-3.2, 4.1, -1.5, 0.5, 0.3, -2.5), MakePose(5.5, 0.0, 2.0, 0, 1.2, 3.0)};

TEST(SensorOracle, BoxRoomRangesMatchRayPlaneDistances) {
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  for (const std::string model : {"vlp16", "os1-64", "depth-camera"}) {
    const auto sensor = Make(scene, Model(model));
    for (const Iso3& T : kPoses) {
      const PointScan scan = sensor->Scan(T, 0.0, 0);
      ASSERT_EQ(scan.size(), sensor->num_rays());
      double worst = 0.0;
      for (size_t i = 0; i < scan.size(); ++i) {
        const double expected = BoxExitDistance(kLo, kHi, T.translation(), WorldDir(*sensor, T, i));
        ASSERT_EQ(scan.hit[i], 1) << model << " ray " << i << " leaked through a closed box";
        worst = std::max(worst, std::abs(scan.points_sensor[i].cast<double>().norm() - expected));
      }
      EXPECT_LT(worst, kTolM) << model;
    }
  }
}

TEST(SensorOracle, PacketAndSingleRayCastsAgree) {
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  auto sensor = Make(scene, Model("os1-64"));
  auto& caster = dynamic_cast<RaycastSensor&>(*sensor).caster();
  const Iso3 T = kPoses[1];
  const PointScan packet = sensor->Scan(T, 0.0, 3);
  caster.set_mode(CastMode::kSingle);
  const PointScan single = sensor->Scan(T, 0.0, 3);
  ASSERT_EQ(packet.size(), single.size());
  for (size_t i = 0; i < packet.size(); ++i) {
    ASSERT_EQ(packet.hit[i], single.hit[i]);
    ASSERT_LT((packet.points_world[i] - single.points_world[i]).norm(), 1e-4f);
  }
  // Every tile shape gives the same ranges (a ray's answer does not depend on its packet mates).
  caster.set_mode(CastMode::kPacket16);
  for (const auto& [tr, tc] : {std::pair{1, 16}, {16, 1}, {4, 4}}) {
    caster.set_tile(tr, tc);
    const PointScan s = sensor->Scan(T, 0.0, 3);
    for (size_t i = 0; i < s.size(); ++i) ASSERT_LT((s.points_world[i] - packet.points_world[i]).norm(), 1e-4f);
  }
}

// Without the sensor-frame points (the mission's setting) a scan is the same otherwise, bit for
// bit, with noise and dropouts on, in both cast modes; points_sensor is left empty.
TEST(SensorOracle, WithoutSensorFramePointsTheScanIsTheSame) {
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  SensorOptions o = Model("vlp16");
  o.noise_std_m = 0.02;
  o.dropout_prob = 0.05;
  auto sensor = Make(scene, o);
  auto& caster = dynamic_cast<RaycastSensor&>(*sensor).caster();
  for (const CastMode mode : {CastMode::kPacket16, CastMode::kSingle}) {
    caster.set_mode(mode);
    for (const Iso3& T : kPoses) {
      sensor->set_sensor_frame_points(true);
      const PointScan full = sensor->Scan(T, 0.5, 11);
      sensor->set_sensor_frame_points(false);
      PointScan reused = full;  // sized for both: ScanInto must shrink points_sensor
      sensor->ScanInto(T, 0.5, 11, &reused);
      ASSERT_EQ(full.points_sensor.size(), full.size());
      EXPECT_TRUE(reused.points_sensor.empty());
      ASSERT_EQ(reused.hit, full.hit);
      ASSERT_EQ(reused.points_world.size(), full.points_world.size());
      EXPECT_EQ(0, std::memcmp(reused.points_world.data(), full.points_world.data(),
                               full.points_world.size() * sizeof(Vec3f)));
      EXPECT_GT(full.num_hits(), full.size() / 2);
    }
  }
}

TEST(SensorOracle, TessellatedSphere) {
  constexpr double kR = 5.0;
  const world::TriangleMesh mesh = testing::IcoSphere(kR, 6);  // 81920 triangles
  // Sagitta bound: every vertex is on the sphere, so each triangle's plane lies at distance
  // sqrt(R^2 - rho^2) from the centre (rho its circumradius) and every point of the triangle at
  // least that far. The surface lies in the shell [R_in, R], R_in = sqrt(R^2 - rho_max^2), and a
  // ray from inside exits it between its exits from the two spheres.
  double rho_max = 0.0;
  for (const auto& t : mesh.triangles)
    rho_max =
        std::max(rho_max, testing::Circumradius(mesh.vertices[t[0]].cast<double>(), mesh.vertices[t[1]].cast<double>(),
                                                mesh.vertices[t[2]].cast<double>()));
  const double r_in = std::sqrt(kR * kR - rho_max * rho_max);
  const double sagitta = kR - r_in;
  ASSERT_LT(sagitta, kTolM) << "tessellation too coarse for a 1 mm analytic check";
  const double kFloatEps = 2e-5;  // float vertices and directions at 5 m

  const world::EmbreeScene scene(mesh);
  const auto vlp = Make(scene, Model("vlp16"));
  SensorOptions sparse_o;  // a sparse custom LiDAR for the (quadratic) brute force
  sparse_o.model = "custom";
  sparse_o.channels = 8;
  sparse_o.vertical_fov_deg = 170;
  sparse_o.horizontal_fov_deg = 360;
  sparse_o.azimuth_steps = 48;
  const auto sparse = Make(scene, sparse_o);

  const Iso3 poses[] = {MakePose(0, 0, 0, 0, 0, 0), MakePose(1.0, -0.5, 0.3, 0.2, -0.4, 1.0),
                        MakePose(-2.0, 1.5, -1.0, -0.3, 0.6, -2.0)};
  for (const Iso3& T : poses) {
    const Vec3 o = T.translation();
    // Analytic sphere: every VLP-16 ray.
    const PointScan scan = vlp->Scan(T, 0.0, 0);
    for (size_t i = 0; i < scan.size(); ++i) {
      ASSERT_EQ(scan.hit[i], 1);
      const Vec3 d = WorldDir(*vlp, T, i);
      const double r = scan.points_sensor[i].cast<double>().norm();
      ASSERT_GE(r, testing::SphereExitDistance(r_in, o, d) - kFloatEps) << "ray " << i;
      ASSERT_LE(r, testing::SphereExitDistance(kR, o, d) + kFloatEps) << "ray " << i;
      ASSERT_LT(std::abs(r - testing::SphereExitDistance(kR, o, d)), kTolM);
    }
    // Brute force over all triangles: 384 rays x 81920 triangles.
    const PointScan s2 = sparse->Scan(T, 0.0, 0);
    for (size_t i = 0; i < s2.size(); ++i) {
      const Vec3 d = WorldDir(*sparse, T, i);
      const double expected = testing::BruteForceHit(mesh, o, d);
      ASSERT_TRUE(std::isfinite(expected));
      ASSERT_EQ(s2.hit[i], 1);
      ASSERT_NEAR(s2.points_sensor[i].cast<double>().norm(), expected, kTolM) << "ray " << i;
      ASSERT_NEAR(s2.points_sensor[i].cast<double>().norm(), expected, kFloatEps) << "ray " << i;
    }
  }
}

TEST(SensorOracle, MissesBeyondMaxRangeArePlacedAtMaxRange) {
  // Walls at 5 m (-x) and 50 m (+x), 5 m (+-y, +-z): with max range 20 m only some rays hit.
  const Vec3 lo(-5, -5, -5), hi(50, 5, 5);
  const world::EmbreeScene scene(BoxMesh(lo, hi));
  SensorOptions o = Model("vlp16", 20.0);
  const auto sensor = Make(scene, o);
  const Iso3 T = MakePose(0, 0, 0, 0, 0, 0.3);
  const PointScan scan = sensor->Scan(T, 1.5, 0);
  EXPECT_EQ(scan.max_range_m, 20.0f);
  EXPECT_EQ(scan.t_s, 1.5);
  size_t hits = 0, misses = 0;
  for (size_t i = 0; i < scan.size(); ++i) {
    const Vec3 d = WorldDir(*sensor, T, i);
    const double expected = BoxExitDistance(lo, hi, T.translation(), d);
    if (std::abs(expected - 20.0) < 1e-3) continue;  // grazing the cut-off: either is right
    const Vec3f& dir = sensor->pattern().directions_sensor[i];
    if (expected < 20.0) {
      ASSERT_EQ(scan.hit[i], 1) << i;
      ++hits;
    } else {
      ASSERT_EQ(scan.hit[i], 0) << i;
      ASSERT_NEAR(scan.points_sensor[i].norm(), 20.0f, 1e-4f);
      ASSERT_LT((scan.points_sensor[i] / 20.0f - dir).norm(), 1e-6f);  // along the ray
      ++misses;
    }
  }
  EXPECT_GT(hits, 1000u);
  EXPECT_GT(misses, 1000u);
  EXPECT_EQ(scan.num_hits(), hits);
}

TEST(SensorOracle, NothingInRangeIsAllMisses) {
  const world::EmbreeScene scene(BoxMesh(Vec3(-100, -100, -100), Vec3(100, 100, 100)));
  const auto sensor = Make(scene, Model("vlp16", 10.0));
  const PointScan scan = sensor->Scan(MakePose(1, 2, 3, 0.1, 0.2, 0.3), 0.0, 0);
  EXPECT_EQ(scan.num_hits(), 0u);
  for (size_t i = 0; i < scan.size(); ++i) ASSERT_NEAR(scan.points_sensor[i].norm(), 10.0f, 1e-5f);
}

TEST(SensorOracle, ReturnsInsideMinRangeAreDiscarded) {
  const Vec3 lo(-1, -1, -1), hi(3, 1, 1);
  const world::EmbreeScene scene(BoxMesh(lo, hi));
  SensorOptions o = Model("vlp16", 30.0);
  o.min_range_m = 1.5;
  const auto sensor = Make(scene, o);
  const Iso3 T = Iso3::Identity();
  const PointScan scan = sensor->Scan(T, 0.0, 0);
  size_t near = 0;
  for (size_t i = 0; i < scan.size(); ++i) {
    const double expected = BoxExitDistance(lo, hi, T.translation(), WorldDir(*sensor, T, i));
    if (std::abs(expected - 1.5) < 1e-4) continue;
    if (expected < 1.5) {
      ++near;
      ASSERT_EQ(scan.hit[i], PointScan::kNoReturn);
      ASSERT_NEAR(scan.points_sensor[i].norm(), 30.0f, 1e-4f);
    } else {
      ASSERT_EQ(scan.hit[i], 1);
      ASSERT_NEAR(scan.points_sensor[i].cast<double>().norm(), expected, kTolM);
    }
  }
  EXPECT_GT(near, 1000u);
}

TEST(SensorOracle, WorldPointsAreThePoseTimesSensorPoints) {
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  SensorOptions o = Model("os1-64");
  o.noise_std_m = 0.03;
  o.dropout_prob = 0.1;
  const auto sensor = Make(scene, o);
  for (const Iso3& T : kPoses) {
    const PointScan scan = sensor->Scan(T, 0.0, 11);
    EXPECT_TRUE(scan.T_world_sensor.isApprox(T));
    EXPECT_TRUE(scan.origin_world().isApprox(T.translation()));
    for (size_t i = 0; i < scan.size(); ++i) {
      const Vec3 expected = T * scan.points_sensor[i].cast<double>();
      ASSERT_LT((scan.points_world[i].cast<double>() - expected).norm(), 1e-4) << i;
    }
  }
}

TEST(SensorDeterminism, SameSeedAndIndexGiveIdenticalScans) {
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  SensorOptions o = Model("vlp16");
  o.noise_std_m = 0.02;
  o.dropout_prob = 0.05;
  const auto a = Make(scene, o, 42);
  const auto b = Make(scene, o, 42);
  const auto c = Make(scene, o, 43);
  const Iso3 T = kPoses[2];
  auto same = [](const PointScan& x, const PointScan& y) {
    return x.hit == y.hit && x.points_sensor == y.points_sensor && x.points_world == y.points_world;
  };
  a->set_num_threads(1);
  const PointScan one = a->Scan(T, 0.0, 5);
  a->set_num_threads(2);
  const PointScan two = a->Scan(T, 0.0, 5);
  a->set_num_threads(0);
  const PointScan all = a->Scan(T, 0.0, 5);
  EXPECT_TRUE(same(one, two)) << "1 thread vs 2 threads";
  EXPECT_TRUE(same(one, all));
  EXPECT_TRUE(same(one, b->Scan(T, 0.0, 5))) << "a second sensor with the same seed";
  EXPECT_TRUE(same(one, a->Scan(T, 0.0, 5))) << "repeated scan";
  EXPECT_FALSE(same(one, a->Scan(T, 0.0, 6))) << "another scan index draws other noise";
  EXPECT_FALSE(same(one, c->Scan(T, 0.0, 5))) << "another seed draws other noise";
  // Block size changes the split of the work, not the output.
  auto& caster = dynamic_cast<RaycastSensor&>(*a).caster();
  caster.set_block_packets(1);
  EXPECT_TRUE(same(one, a->Scan(T, 0.0, 5)));
  caster.set_block_packets(1000);
  EXPECT_TRUE(same(one, a->Scan(T, 0.0, 5)));
  // A reused scan is overwritten entirely.
  PointScan reused = a->Scan(T, 0.0, 9);
  a->ScanInto(T, 0.0, 5, &reused);
  EXPECT_TRUE(same(one, reused));
}

}  // namespace
}  // namespace cb::sensor

namespace cb::sensor {
namespace {

TEST(SensorOracle, PlainLoopReferenceAgreesWithTheSensor) {
  // The benchmark's plain alternative must cast the same rays: equal ranges within float noise.
  const world::EmbreeScene scene(BoxMesh(kLo, kHi));
  const auto sensor = Make(scene, Model("vlp16"));
  const Iso3 T = kPoses[1];
  const PointScan scan = sensor->Scan(T, 0.0, 0);
  std::vector<float> range;
  EXPECT_EQ(CastOneRayAtATime(scene, sensor->pattern(), T, 30.0f, &range), scan.num_hits());
  ASSERT_EQ(range.size(), scan.size());
  for (size_t i = 0; i < range.size(); ++i) ASSERT_NEAR(range[i], scan.points_sensor[i].norm(), 1e-4f);
}

TEST(SensorOracle, SyntheticTunnelIsClosed) {
  // The benchmark stand-in world: from its centre line no ray escapes through the wall.
  const world::TriangleMesh mesh = SyntheticTunnelMesh();
  EXPECT_GT(mesh.num_triangles(), 200000u);
  const world::EmbreeScene scene(mesh);
  SensorOptions o = Model("vlp16", 500.0);
  const auto sensor = Make(scene, o);
  Iso3 T = Iso3::Identity();
  T.translation() = SyntheticTunnelCentre(60.0);
  EXPECT_EQ(sensor->Scan(T, 0.0, 0).num_hits(), sensor->num_rays());
}

}  // namespace
}  // namespace cb::sensor

namespace cb::sensor {
namespace {

TEST(SensorOracle, PaperCaveAgainstBruteForce) {
  // The committed paper-scale cave: from its start pose, every VLP-16 ray of a closed cave
  // returns, and a sample of rays agrees with brute-force Möller–Trumbore over all triangles.
  const std::string path = std::string(CAVEBENCH_SOURCE_DIR) + "/worlds/paper_cave.yaml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const world::World w = world::LoadWorld(path);
  const world::EmbreeScene scene(w.mesh);
  const auto sensor = Make(scene, Model("vlp16", 200.0));
  const Iso3 T = w.start.ToIsometry();
  const PointScan scan = sensor->Scan(T, 0.0, 0);
  EXPECT_EQ(scan.num_hits(), scan.size());
  for (size_t i = 0; i < scan.size(); i += 577) {
    const double expected = testing::BruteForceHit(w.mesh, T.translation(), WorldDir(*sensor, T, i));
    ASSERT_NEAR(scan.points_sensor[i].cast<double>().norm(), expected, kTolM) << "ray " << i;
  }
}

}  // namespace
}  // namespace cb::sensor
