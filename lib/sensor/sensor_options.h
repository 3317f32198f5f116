// The scenario's `sensor:` block: which range sensor the MAV carries and how it is degraded.
// Keys: the model, its range, rate and noise (`sensor: {model: vlp16, max_range_m: 30, rate_hz: 10,
// noise_std_m: 0.0}`), the geometry of the custom model and of the depth camera, dropouts and a
// minimum range.
//
// Models: `vlp16` (Velodyne VLP-16: 16 channels evenly over +-15 deg, 1800 azimuth
// steps, 10 Hz), `os1-64` (Ouster OS1-64: 64 channels evenly over 33.2 deg, 1024 azimuth steps, or
// 2048 or 512 with `azimuth_steps`, its three lidar modes), `custom` (every geometry key given),
// and `depth-camera` (a pinhole depth camera, since the paper takes a LiDAR or a depth cloud).
//
// Geometry keys left at 0 take the model's value; a non-zero value overrides it. For `custom` the
// LiDAR geometry keys are required. Keys that do not apply to the model (camera size on a LiDAR,
// channels on a camera) are an error rather than silently ignored. The manufacturer's maximum range
// (VLP-16 100 m, OS1-64 120 m) is not the default: the scenario's max_range_m (30 m) is.
//
// This is not a sensor: it only describes one. sensor.h builds the Sensor from it.
#pragma once

#include <string>
#include <vector>

#include "core/options.h"

namespace cb::sensor {

/// Names accepted by `sensor.model`.
inline const std::vector<std::string>& SensorModelNames() {
  static const std::vector<std::string> names = {"vlp16", "os1-64", "custom", "depth-camera"};
  return names;
}

struct SensorOptions {
  /// vlp16 | os1-64 | custom | depth-camera.
  std::string model = "vlp16";
  /// Farthest return (m), Euclidean along the ray. A ray with no surface closer is a miss; its point
  /// is placed at this range. 30 m by default (the scenario default, not the datasheet's 100 m).
  double max_range_m = 30.0;
  /// Returns closer than this (m) are discarded (reported as no return): 0 by default.
  double min_range_m = 0.0;
  /// Sweeps (or frames) per simulated second (Hz); 10 by default.
  double rate_hz = 10.0;
  /// Standard deviation of the Gaussian range noise added along each ray (m); 0 by default.
  double noise_std_m = 0.0;
  /// Probability that a ray returns nothing although it hit a surface, in [0, 1); 0 by default.
  double dropout_prob = 0.0;

  // --- LiDAR geometry (vlp16, os1-64, custom); 0 = the model's value -----------------------------
  /// Laser channels (rings), evenly spaced over vertical_fov_deg; vlp16 16, os1-64 64.
  int channels = 0;
  /// Vertical field of view (deg), lowest to highest channel, symmetric about the horizon;
  /// vlp16 30, os1-64 33.2. For the depth camera: 0 = square pixels.
  double vertical_fov_deg = 0.0;
  /// Horizontal field of view (deg), centred on the sensor's +x axis; LiDAR 360, camera 87.
  double horizontal_fov_deg = 0.0;
  /// Azimuth steps (columns) per sweep over horizontal_fov_deg; vlp16 1800, os1-64 1024.
  int azimuth_steps = 0;

  // --- Depth camera geometry (depth-camera); 0 = the model's value -------------------------------
  /// Image width and height (pixels); 320 x 240 by default.
  int width_px = 0;
  int height_px = 0;

  template <class V>
  void Visit(V& v) {
    v("model", model, "sensor model", Check::OneOf(SensorModelNames()));
    v("max_range_m", max_range_m, "farthest return; misses are placed at this range (m)", Check::Positive());
    v("min_range_m", min_range_m, "returns closer than this are discarded (m)", Check::NonNegative());
    v("rate_hz", rate_hz, "sweeps per simulated second (Hz)", Check::Positive());
    v("noise_std_m", noise_std_m, "Gaussian range noise, standard deviation (m)", Check::NonNegative());
    v("dropout_prob", dropout_prob, "probability that a ray returns nothing", Check::Interval(0.0, 1.0, false, true));
    v("channels", channels, "LiDAR channels; 0 = the model's (vlp16 16, os1-64 64)", Check::NonNegative());
    v("vertical_fov_deg", vertical_fov_deg,
      "vertical FOV (deg); 0 = the model's (vlp16 30, os1-64 33.2, camera: square pixels)", Check::Range(0.0, 180.0));
    v("horizontal_fov_deg", horizontal_fov_deg, "horizontal FOV (deg); 0 = the model's (LiDAR 360, camera 87)",
      Check::Range(0.0, 360.0));
    v("azimuth_steps", azimuth_steps, "LiDAR columns per sweep; 0 = the model's (1800, 1024)", Check::NonNegative());
    v("width_px", width_px, "depth camera width (pixels); 0 = 320", Check::NonNegative());
    v("height_px", height_px, "depth camera height (pixels); 0 = 240", Check::NonNegative());
  }

  /// True for the spinning LiDAR models (vlp16, os1-64, custom).
  bool is_lidar() const { return model != "depth-camera"; }

  /// Checks the options as a whole (single-field ranges, cross-field constraints such as
  /// min_range_m < max_range_m, keys that do not apply to the model, required custom keys).
  /// On failure returns false and, if given, sets *key (dotted, without prefix) and *error.
  bool IsValid(std::string* key = nullptr, std::string* error = nullptr) const;

  /// Throws InputError(file, prefix + "." + key, message) when !IsValid. The CLI calls this once
  /// (MakeSensor does too, with an empty file).
  void Validate(const std::string& file = "", const std::string& prefix = "sensor") const;

  /// A copy with every 0 geometry key replaced by the model's value. Requires IsValid().
  SensorOptions Resolved() const;
};

}  // namespace cb::sensor
