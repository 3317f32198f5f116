// Noise and dropout statistics over many rays in a box room, where the true range of every ray is
// known analytically: the range error has mean ~0 and standard deviation ~noise_std_m and is
// Gaussian-shaped; the dropout fraction matches dropout_prob; dropped rays lie at max range.
#include <gtest/gtest.h>

#include <cmath>

#include "sensor/sensor.h"
#include "test_meshes.h"

namespace cb::sensor {
namespace {

const Vec3 kLo(-4.0, -3.0, -2.0), kHi(6.0, 5.0, 2.5);

TEST(SensorNoise, GaussianRangeNoiseStatistics) {
  const world::EmbreeScene scene(testing::BoxMesh(kLo, kHi));
  SensorOptions o;
  o.noise_std_m = 0.05;
  const auto sensor = MakeSensor(o, scene, 3);
  const Iso3 T = testing::MakePose(0.5, 0.2, 0.1, 0.0, 0.1, 0.4);
  double sum = 0, sum2 = 0;
  size_t n = 0, within_1sigma = 0;
  double lag_sum = 0;  // correlation of neighbouring rays' errors
  for (uint64_t k = 0; k < 4; ++k) {
    const PointScan scan = sensor->Scan(T, 0.1 * k, k);
    double prev = 0;
    for (size_t i = 0; i < scan.size(); ++i) {
      ASSERT_EQ(scan.hit[i], 1);
      const Vec3 d = (T.linear() * sensor->pattern().directions_sensor[i].cast<double>()).normalized();
      const double e =
          scan.points_sensor[i].cast<double>().norm() - testing::BoxExitDistance(kLo, kHi, T.translation(), d);
      sum += e;
      sum2 += e * e;
      if (std::abs(e) < 0.05) ++within_1sigma;
      if (i > 0) lag_sum += e * prev;
      prev = e;
      ++n;
    }
  }
  const double mean = sum / n, stddev = std::sqrt(sum2 / n - mean * mean);
  // n = 115200: the standard error of the mean is 0.05 / 339 = 1.5e-4 m, of the std about 1e-4 m.
  EXPECT_LT(std::abs(mean), 7.5e-4) << mean;
  EXPECT_NEAR(stddev, 0.05, 0.001) << stddev;
  EXPECT_NEAR(static_cast<double>(within_1sigma) / n, 0.6827, 0.008);
  EXPECT_LT(std::abs(lag_sum / n) / (0.05 * 0.05), 0.02);  // independent ray to ray
}

TEST(SensorNoise, DropoutFraction) {
  const world::EmbreeScene scene(testing::BoxMesh(kLo, kHi));
  SensorOptions o;
  o.dropout_prob = 0.2;
  o.max_range_m = 25;
  const auto sensor = MakeSensor(o, scene, 3);
  size_t n = 0, dropped = 0;
  for (uint64_t k = 0; k < 2; ++k) {
    const PointScan scan = sensor->Scan(Iso3::Identity(), 0.0, k);
    for (size_t i = 0; i < scan.size(); ++i) {
      ++n;
      if (scan.hit[i] != PointScan::kReturn) {
        ASSERT_EQ(scan.hit[i], PointScan::kNoReturn);  // a dropout, not a miss: clears nothing
        ++dropped;
        ASSERT_NEAR(scan.points_sensor[i].norm(), 25.0f, 1e-4f);
      }
    }
  }
  // n = 57600: binomial standard deviation of the fraction 0.0017.
  EXPECT_NEAR(static_cast<double>(dropped) / n, 0.2, 0.01);
  // No dropouts without the option (closed room: every ray returns).
  const auto clean = MakeSensor(SensorOptions(), scene, 3);
  EXPECT_EQ(clean->Scan(Iso3::Identity(), 0.0, 0).num_hits(), clean->num_rays());
}

}  // namespace
}  // namespace cb::sensor
