// The `sensor:` block: presets resolve to the documented geometry, and every out-of-range or
// inapplicable value is an InputError naming the dotted key.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "core/error.h"
#include "core/options.h"
#include "sensor/sensor.h"
#include "sensor/sensor_options.h"
#include "test_meshes.h"

namespace cb::sensor {
namespace {

SensorOptions FromYaml(const std::string& text) {
  SensorOptions o;
  YamlReader::ReadInto(YAML::Load(text), "scenario.yaml", "sensor", o);
  return o;
}

// The key an InputError names, or "" when nothing is thrown.
template <class F>
std::string ErrorKey(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.key();
  }
  return "";
}

std::string ReadErrorKey(const std::string& text) {
  return ErrorKey([&] { FromYaml(text); });
}
std::string ValidateErrorKey(const std::string& text) {
  return ErrorKey([&] { FromYaml(text).Validate("scenario.yaml"); });
}

TEST(SensorOptions, DefaultsAreTheDesignDefaults) {
  const SensorOptions o;
  EXPECT_EQ(o.model, "vlp16");
  EXPECT_EQ(o.max_range_m, 30.0);
  EXPECT_EQ(o.rate_hz, 10.0);
  EXPECT_EQ(o.noise_std_m, 0.0);
  EXPECT_EQ(o.dropout_prob, 0.0);
  EXPECT_TRUE(o.IsValid());
  EXPECT_NO_THROW(o.Validate());
}

TEST(SensorOptions, PresetsResolve) {
  const SensorOptions v = FromYaml("{model: vlp16}").Resolved();
  EXPECT_EQ(v.channels, 16);
  EXPECT_EQ(v.vertical_fov_deg, 30.0);
  EXPECT_EQ(v.horizontal_fov_deg, 360.0);
  EXPECT_EQ(v.azimuth_steps, 1800);
  const SensorOptions os = FromYaml("{model: os1-64}").Resolved();
  EXPECT_EQ(os.channels, 64);
  EXPECT_DOUBLE_EQ(os.vertical_fov_deg, 33.2);
  EXPECT_EQ(os.azimuth_steps, 1024);
  EXPECT_EQ(FromYaml("{model: os1-64, azimuth_steps: 2048}").Resolved().azimuth_steps, 2048);
  const SensorOptions cam = FromYaml("{model: depth-camera, max_range_m: 8}").Resolved();
  EXPECT_EQ(cam.width_px, 320);
  EXPECT_EQ(cam.height_px, 240);
  EXPECT_EQ(cam.horizontal_fov_deg, 87.0);
  EXPECT_TRUE(cam.IsValid());
  const SensorOptions c = FromYaml(
      "{model: custom, channels: 32, vertical_fov_deg: 40, horizontal_fov_deg: 270, "
      "azimuth_steps: 900, min_range_m: 0.5, max_range_m: 50, rate_hz: 20}");
  EXPECT_NO_THROW(c.Validate());
  EXPECT_EQ(c.Resolved().channels, 32);
  EXPECT_EQ(c.Resolved().azimuth_steps, 900);
}

TEST(SensorOptions, ReaderRejectsOutOfRangeValues) {
  EXPECT_EQ(ReadErrorKey("{max_range_m: -5}"), "sensor.max_range_m");
  EXPECT_EQ(ReadErrorKey("{max_range_m: 0}"), "sensor.max_range_m");
  EXPECT_EQ(ReadErrorKey("{min_range_m: -0.1}"), "sensor.min_range_m");
  EXPECT_EQ(ReadErrorKey("{rate_hz: 0}"), "sensor.rate_hz");
  EXPECT_EQ(ReadErrorKey("{noise_std_m: -0.01}"), "sensor.noise_std_m");
  EXPECT_EQ(ReadErrorKey("{dropout_prob: 1.0}"), "sensor.dropout_prob");
  EXPECT_EQ(ReadErrorKey("{dropout_prob: -0.1}"), "sensor.dropout_prob");
  EXPECT_EQ(ReadErrorKey("{channels: -1}"), "sensor.channels");
  EXPECT_EQ(ReadErrorKey("{channels: 2.5}"), "sensor.channels");
  EXPECT_EQ(ReadErrorKey("{azimuth_steps: -3}"), "sensor.azimuth_steps");
  EXPECT_EQ(ReadErrorKey("{horizontal_fov_deg: 400}"), "sensor.horizontal_fov_deg");
  EXPECT_EQ(ReadErrorKey("{vertical_fov_deg: -1}"), "sensor.vertical_fov_deg");
  EXPECT_EQ(ReadErrorKey("{model: hdl64}"), "sensor.model");
  EXPECT_EQ(ReadErrorKey("{max_range: 30}"), "sensor.max_range");  // unknown key
  EXPECT_EQ(ReadErrorKey("{max_range_m: far}"), "sensor.max_range_m");
}

TEST(SensorOptions, ValidateRejectsInconsistentOptions) {
  // Zero channels (or steps, or FOV) for the custom model: these keys are required there.
  EXPECT_EQ(ValidateErrorKey("{model: custom, channels: 0, vertical_fov_deg: 30, "
                             "horizontal_fov_deg: 360, azimuth_steps: 100}"),
            "sensor.channels");
  EXPECT_EQ(ValidateErrorKey("{model: custom, channels: 8, vertical_fov_deg: 30, "
                             "horizontal_fov_deg: 360}"),
            "sensor.azimuth_steps");
  EXPECT_EQ(ValidateErrorKey("{model: custom, channels: 8, vertical_fov_deg: 30, azimuth_steps: 10}"),
            "sensor.horizontal_fov_deg");
  EXPECT_EQ(ValidateErrorKey("{model: custom, channels: 8, horizontal_fov_deg: 90, azimuth_steps: 10}"),
            "sensor.vertical_fov_deg");
  EXPECT_EQ(ValidateErrorKey("{model: custom, channels: 1, horizontal_fov_deg: 90, azimuth_steps: 10}"),
            "");  // a single-channel (planar) LiDAR needs no vertical FOV
  EXPECT_EQ(ValidateErrorKey("{model: os1-64, azimuth_steps: 1000}"), "sensor.azimuth_steps");
  EXPECT_EQ(ValidateErrorKey("{model: os1-64, azimuth_steps: 512}"), "");
  EXPECT_EQ(ValidateErrorKey("{min_range_m: 40, max_range_m: 30}"), "sensor.min_range_m");
  EXPECT_EQ(ValidateErrorKey("{min_range_m: 30, max_range_m: 30}"), "sensor.min_range_m");
  // Keys that do not apply to the model are errors, not silently ignored.
  EXPECT_EQ(ValidateErrorKey("{model: vlp16, width_px: 640}"), "sensor.width_px");
  EXPECT_EQ(ValidateErrorKey("{model: depth-camera, channels: 16}"), "sensor.channels");
  EXPECT_EQ(ValidateErrorKey("{model: depth-camera, azimuth_steps: 16}"), "sensor.azimuth_steps");
  EXPECT_EQ(ValidateErrorKey("{model: depth-camera, horizontal_fov_deg: 180}"), "sensor.horizontal_fov_deg");
  // Options built in code are held to the same rules as options read from YAML.
  SensorOptions o;
  o.channels = -4;
  std::string key, error;
  EXPECT_FALSE(o.IsValid(&key, &error));
  EXPECT_EQ(key, "channels");
  EXPECT_NE(error.find(">= 0"), std::string::npos);
  o = SensorOptions();
  o.max_range_m = -1;
  EXPECT_EQ(ErrorKey([&] { o.Validate("s.yaml", "sensor"); }), "sensor.max_range_m");
}

TEST(SensorOptions, ErrorMessageNamesFileKeyAndExpectation) {
  try {
    FromYaml(
        "{model: custom, channels: 0, vertical_fov_deg: 30, horizontal_fov_deg: 360, "
        "azimuth_steps: 100}")
        .Validate("scenario.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scenario.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("sensor.channels"), std::string::npos) << what;
    EXPECT_NE(what.find(">= 1"), std::string::npos) << what;
  }
}

TEST(SensorOptions, MakeSensorValidates) {
  const world::EmbreeScene scene(testing::BoxMesh(Vec3(-1, -1, -1), Vec3(1, 1, 1)));
  SensorOptions o;
  o.model = "custom";  // no geometry given
  EXPECT_THROW(MakeSensor(o, scene, 1), InputError);
  o = SensorOptions();
  o.dropout_prob = 1.5;
  EXPECT_THROW(MakeSensor(o, scene, 1), InputError);
  EXPECT_NO_THROW(MakeSensor(SensorOptions(), scene, 1));
}

TEST(SensorOptions, ListsEveryKeyWithItsDefault) {
  const auto docs = OptionLister::List(SensorOptions(), "sensor");
  bool found = false;
  for (const auto& d : docs)
    if (d.key == "sensor.max_range_m") {
      found = true;
      EXPECT_EQ(d.default_value, "30");
    }
  EXPECT_TRUE(found);
  EXPECT_EQ(docs.size(), 12u);
}

}  // namespace
}  // namespace cb::sensor
