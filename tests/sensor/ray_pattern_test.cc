// Ray count and angular layout of each preset, checked from the ray directions themselves
// (elevation = asin z, azimuth = atan2(y, x)), and the packet tiling covering every ray once.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sensor/ray_pattern.h"
#include "sensor/sensor_options.h"

namespace cb::sensor {
namespace {

constexpr double kAngleTol = 1e-6;  // rad (directions are stored as floats)

SensorOptions Preset(const std::string& model, int azimuth_steps = 0) {
  SensorOptions o;
  o.model = model;
  o.azimuth_steps = azimuth_steps;
  return o.Resolved();
}

double Elevation(const Vec3f& d) { return std::asin(static_cast<double>(d.z())); }
double Azimuth(const Vec3f& d) { return std::atan2(static_cast<double>(d.y()), static_cast<double>(d.x())); }

// Checks a LiDAR pattern against channels evenly over [-vfov/2, vfov/2] and azimuth steps evenly
// over the horizontal FOV, in column-major order.
void ExpectLidarLayout(const RayPattern& p, int channels, double vfov_deg, int steps, double hfov_deg) {
  ASSERT_EQ(p.rows, channels);
  ASSERT_EQ(p.cols, steps);
  ASSERT_EQ(p.size(), static_cast<size_t>(channels) * steps);
  const double lo = -DegToRad(vfov_deg) / 2, step_el = channels > 1 ? DegToRad(vfov_deg) / (channels - 1) : 0;
  const double step_az = DegToRad(hfov_deg) / steps;
  for (int col = 0; col < steps; ++col)
    for (int ch = 0; ch < channels; ++ch) {
      const size_t i = static_cast<size_t>(col) * channels + ch;  // column-major ray order
      const Vec3f& d = p.directions_sensor[i];
      ASSERT_NEAR(d.norm(), 1.0, 1e-6);
      ASSERT_NEAR(Elevation(d), lo + ch * step_el, kAngleTol) << "ray " << i;
      const double az = -DegToRad(hfov_deg) / 2 + (col + 0.5) * step_az;
      ASSERT_NEAR(WrapAngle(Azimuth(d) - az), 0.0, kAngleTol) << "ray " << i;
    }
}

TEST(RayPattern, Vlp16) {
  const RayPattern p = MakeLidarPattern(Preset("vlp16"));
  ExpectLidarLayout(p, 16, 30.0, 1800, 360.0);
  EXPECT_EQ(p.size(), 28800u);
  // 2 deg between channels, -15 and +15 at the ends, 0.2 deg azimuth resolution.
  EXPECT_NEAR(RadToDeg(Elevation(p.directions_sensor[0])), -15.0, 1e-4);
  EXPECT_NEAR(RadToDeg(Elevation(p.directions_sensor[15])), 15.0, 1e-4);
  EXPECT_NEAR(RadToDeg(Elevation(p.directions_sensor[1]) - Elevation(p.directions_sensor[0])), 2.0, 1e-4);
  EXPECT_NEAR(RadToDeg(Azimuth(p.directions_sensor[16]) - Azimuth(p.directions_sensor[0])), 0.2, 1e-4);
}

TEST(RayPattern, Os1_64) {
  const RayPattern p1024 = MakeLidarPattern(Preset("os1-64"));
  ExpectLidarLayout(p1024, 64, 33.2, 1024, 360.0);
  EXPECT_EQ(p1024.size(), 65536u);
  EXPECT_NEAR(RadToDeg(Elevation(p1024.directions_sensor[63]) - Elevation(p1024.directions_sensor[0])), 33.2, 1e-4);
  const RayPattern p2048 = MakeLidarPattern(Preset("os1-64", 2048));
  ExpectLidarLayout(p2048, 64, 33.2, 2048, 360.0);
  EXPECT_EQ(p2048.size(), 131072u);
}

TEST(RayPattern, CustomPartialFov) {
  SensorOptions o;
  o.model = "custom";
  o.channels = 5;
  o.vertical_fov_deg = 20;
  o.horizontal_fov_deg = 90;
  o.azimuth_steps = 30;
  ASSERT_TRUE(o.IsValid());
  const RayPattern p = MakeLidarPattern(o.Resolved());
  ExpectLidarLayout(p, 5, 20.0, 30, 90.0);
  for (const Vec3f& d : p.directions_sensor) EXPECT_LE(std::abs(Azimuth(d)), DegToRad(45.0) + 1e-6);
  o.channels = 1;
  o.vertical_fov_deg = 0;
  const RayPattern planar = MakeLidarPattern(o.Resolved());
  for (const Vec3f& d : planar.directions_sensor) EXPECT_NEAR(d.z(), 0.0, 1e-7);
}

TEST(RayPattern, DepthCameraPinhole) {
  SensorOptions o;
  o.model = "depth-camera";
  const SensorOptions r = o.Resolved();
  const RayPattern p = MakeDepthCameraPattern(r);
  ASSERT_EQ(p.rows, 240);
  ASSERT_EQ(p.cols, 320);
  ASSERT_EQ(p.size(), 320u * 240u);
  // Project each ray onto the image plane x = 1: pixel centres on a regular grid whose outer
  // edges span the horizontal FOV; square pixels, so the vertical pitch equals the horizontal.
  const double half_w = std::tan(DegToRad(87.0) / 2);  // image-plane half width at x = 1
  const double pitch = 2 * half_w / 320;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const Vec3f& d = p.directions_sensor[static_cast<size_t>(v) * 320 + u];  // row-major
      ASSERT_GT(d.x(), 0.f);
      ASSERT_NEAR(d.norm(), 1.0, 1e-6);
      ASSERT_NEAR(-d.y() / d.x(), -half_w + (u + 0.5) * pitch, 1e-6);
      ASSERT_NEAR(-d.z() / d.x(), -120 * pitch + (v + 0.5) * pitch, 1e-6);
    }
  // With a vertical FOV given, the rows span it instead.
  o.vertical_fov_deg = 40;
  const RayPattern q = MakeDepthCameraPattern(o.Resolved());
  const double half_h = std::tan(DegToRad(20.0));
  const Vec3f& top = q.directions_sensor[0];
  EXPECT_NEAR(top.z() / top.x(), half_h - 0.5 * (2 * half_h / 240), 1e-6);
}

TEST(RayPattern, PacketsCoverEveryRayOnce) {
  for (const auto& [model, steps] : {std::pair<std::string, int>{"vlp16", 0}, {"os1-64", 0}, {"os1-64", 2048}}) {
    const RayPattern p = MakeLidarPattern(Preset(model, steps));
    for (const auto& [tr, tc] : {std::pair{1, 16}, {2, 8}, {4, 4}, {8, 2}, {16, 1}}) {
      const auto packets = MakePackets(p, tr, tc);
      std::vector<int> seen(p.size(), 0);
      for (const auto& k : packets) {
        ASSERT_EQ(reinterpret_cast<uintptr_t>(&k) % 64, 0u);
        for (int l = 0; l < 16; ++l) {
          ASSERT_EQ(k.valid[l], l < k.count ? -1 : 0);
          if (l < k.count) {
            ++seen[k.index[l]];
            ASSERT_EQ(k.dx[l], p.directions_sensor[k.index[l]].x());
          }
        }
      }
      for (size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << model << " ray " << i;
    }
  }
  // A camera whose size is not a multiple of the tile: padded edge tiles.
  SensorOptions o;
  o.model = "depth-camera";
  o.width_px = 37;
  o.height_px = 23;
  const RayPattern cam = MakeDepthCameraPattern(o.Resolved());
  size_t total = 0;
  for (const auto& k : MakePackets(cam, 4, 4)) total += k.count;
  EXPECT_EQ(total, 37u * 23u);
}

TEST(RayPattern, ChooseTileKeepsPacketsCompact) {
  // VLP-16: channels 2 deg apart, columns 0.2 deg apart: a 2 x 8 tile (2 x 1.6 deg) beats a full
  // column (30 deg tall). OS1-64 at 1024: 0.53 x 0.35 deg cells, so 4 x 4.
  EXPECT_EQ(ChooseTile(MakeLidarPattern(Preset("vlp16"))), std::make_pair(2, 8));
  EXPECT_EQ(ChooseTile(MakeLidarPattern(Preset("os1-64"))), std::make_pair(4, 4));
}

}  // namespace
}  // namespace cb::sensor
