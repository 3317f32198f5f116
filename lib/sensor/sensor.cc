#include "sensor/sensor.h"

namespace cb::sensor {

std::unique_ptr<Sensor> MakeSensor(const SensorOptions& options, const world::EmbreeScene& scene, uint64_t seed) {
  options.Validate();
  const SensorOptions resolved = options.Resolved();
  if (resolved.is_lidar()) return std::make_unique<SpinningLidar>(scene, resolved, seed);
  return std::make_unique<DepthCamera>(scene, resolved, seed);
}

}  // namespace cb::sensor
