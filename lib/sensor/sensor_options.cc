#include "sensor/sensor_options.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace cb::sensor {

namespace {

std::string Num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// Runs every check; returns false on the first failure.
bool Fail(std::string* key, std::string* error, const std::string& k, const std::string& e) {
  if (key) *key = k;
  if (error) *error = e;
  return false;
}

}  // namespace

bool SensorOptions::IsValid(std::string* key, std::string* error) const {
  // Single-field checks, repeated here so that options built in code (not read from YAML) are
  // held to the same rules.
  if (!Check::OneOf(SensorModelNames()).Accepts(model))
    return Fail(key, error, "model",
                "expected " + Check::OneOf(SensorModelNames()).Describe() + " (got '" + model + "')");
  if (!(max_range_m > 0.0) || !std::isfinite(max_range_m))
    return Fail(key, error, "max_range_m", "expected a finite number > 0 (got " + Num(max_range_m) + ")");
  if (!(min_range_m >= 0.0))
    return Fail(key, error, "min_range_m", "expected a number >= 0 (got " + Num(min_range_m) + ")");
  if (!(min_range_m < max_range_m))
    return Fail(key, error, "min_range_m",
                "expected less than max_range_m = " + Num(max_range_m) + " (got " + Num(min_range_m) + ")");
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    return Fail(key, error, "rate_hz", "expected a finite number > 0 (got " + Num(rate_hz) + ")");
  if (!(noise_std_m >= 0.0) || !std::isfinite(noise_std_m))
    return Fail(key, error, "noise_std_m", "expected a finite number >= 0 (got " + Num(noise_std_m) + ")");
  if (!(dropout_prob >= 0.0 && dropout_prob < 1.0))
    return Fail(key, error, "dropout_prob", "expected a number in [0, 1) (got " + Num(dropout_prob) + ")");
  if (channels < 0) return Fail(key, error, "channels", "expected an integer >= 0 (got " + Num(channels) + ")");
  if (azimuth_steps < 0)
    return Fail(key, error, "azimuth_steps", "expected an integer >= 0 (got " + Num(azimuth_steps) + ")");
  if (width_px < 0) return Fail(key, error, "width_px", "expected an integer >= 0 (got " + Num(width_px) + ")");
  if (height_px < 0) return Fail(key, error, "height_px", "expected an integer >= 0 (got " + Num(height_px) + ")");
  if (!(vertical_fov_deg >= 0.0 && vertical_fov_deg <= 180.0))
    return Fail(key, error, "vertical_fov_deg", "expected a number in [0, 180] (got " + Num(vertical_fov_deg) + ")");
  if (!(horizontal_fov_deg >= 0.0 && horizontal_fov_deg <= 360.0))
    return Fail(key, error, "horizontal_fov_deg",
                "expected a number in [0, 360] (got " + Num(horizontal_fov_deg) + ")");

  if (is_lidar()) {
    if (width_px != 0 || height_px != 0)
      return Fail(key, error, width_px != 0 ? "width_px" : "height_px",
                  "applies to model depth-camera only (model is " + model + "); remove it");
    if (model == "os1-64" && azimuth_steps != 0 && azimuth_steps != 512 && azimuth_steps != 1024 &&
        azimuth_steps != 2048)
      return Fail(key, error, "azimuth_steps",
                  "expected 512, 1024 or 2048 for model os1-64 (its lidar modes), or 0 for 1024 (got " +
                      Num(azimuth_steps) + "); use model custom for other resolutions");
    if (model == "custom") {
      if (channels < 1)
        return Fail(key, error, "channels", "expected an integer >= 1 for model custom (got " + Num(channels) + ")");
      if (azimuth_steps < 1)
        return Fail(key, error, "azimuth_steps",
                    "expected an integer >= 1 for model custom (got " + Num(azimuth_steps) + ")");
      if (!(horizontal_fov_deg > 0.0))
        return Fail(key, error, "horizontal_fov_deg",
                    "expected a number in (0, 360] for model custom (got " + Num(horizontal_fov_deg) + ")");
      if (channels > 1 && !(vertical_fov_deg > 0.0))
        return Fail(key, error, "vertical_fov_deg",
                    "expected a number in (0, 180] for model custom with more than one channel (got " +
                        Num(vertical_fov_deg) + ")");
    }
    const SensorOptions r = Resolved();
    if (r.vertical_fov_deg > 180.0) return Fail(key, error, "vertical_fov_deg", "expected a number in (0, 180]");
  } else {
    if (channels != 0 || azimuth_steps != 0)
      return Fail(key, error, channels != 0 ? "channels" : "azimuth_steps",
                  "applies to the LiDAR models only (model is depth-camera); use width_px and height_px");
    // A pinhole camera sees less than a half-space.
    if (horizontal_fov_deg >= 180.0)
      return Fail(key, error, "horizontal_fov_deg",
                  "expected a number in (0, 180) for a pinhole depth camera (got " + Num(horizontal_fov_deg) + ")");
    if (vertical_fov_deg >= 180.0)
      return Fail(key, error, "vertical_fov_deg",
                  "expected a number in [0, 180) for a pinhole depth camera (got " + Num(vertical_fov_deg) + ")");
  }
  return true;
}

void SensorOptions::Validate(const std::string& file, const std::string& prefix) const {
  std::string key, error;
  if (!IsValid(&key, &error)) throw InputError(file, prefix.empty() ? key : prefix + "." + key, error);
}

SensorOptions SensorOptions::Resolved() const {
  SensorOptions r = *this;
  auto fill = [](auto& field, auto value) {
    if (field == 0) field = value;
  };
  if (model == "vlp16") {
    fill(r.channels, 16);
    fill(r.vertical_fov_deg, 30.0);
    fill(r.horizontal_fov_deg, 360.0);
    fill(r.azimuth_steps, 1800);
  } else if (model == "os1-64") {
    fill(r.channels, 64);
    fill(r.vertical_fov_deg, 33.2);
    fill(r.horizontal_fov_deg, 360.0);
    fill(r.azimuth_steps, 1024);
  } else if (model == "depth-camera") {
    fill(r.width_px, 320);
    fill(r.height_px, 240);
    fill(r.horizontal_fov_deg, 87.0);  // as an Intel RealSense D435 depth stream
    // vertical_fov_deg stays 0: square pixels, derived from the aspect ratio.
  }
  return r;
}

}  // namespace cb::sensor
