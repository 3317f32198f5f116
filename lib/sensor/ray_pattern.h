// The fixed ray layout of a range sensor, in the sensor frame (x forward, y left, z up), computed
// once per sensor: a rows x cols grid of unit directions (LiDAR: channels x azimuth steps; depth
// camera: image rows x columns) in the order the scan reports them, and the grouping of those rays
// into coherent 16-ray packets (tiles of neighbouring rows and columns) for rtcIntersect16.
//
// This is geometry only: no scene, no noise. ray_caster.h casts a pattern; sensor.h names the models.
// It reproduces the angular layouts of the models (VLP-16: 16 channels over +-15 deg, 1800 azimuth
// steps; OS1-64: 64 channels over 33.2 deg, 1024 or 2048 steps; a pinhole depth camera).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "sensor/sensor_options.h"

namespace cb::sensor {

/// A sensor's rays. For a LiDAR the ray order is column-major, as a spinning LiDAR reports them
/// (index = col * rows + row: all channels of the first azimuth, then the next azimuth); for the
/// depth camera it is row-major image order (index = row * cols + col, top row first).
struct RayPattern {
  int rows = 0;                          // LiDAR channels (lowest elevation first) or image rows (top first)
  int cols = 0;                          // LiDAR azimuth steps or image columns (left first)
  bool column_major = true;              // ray order, see above
  std::vector<Vec3f> directions_sensor;  // unit vectors, one per ray, in ray order
  // LiDAR only (empty for the camera): the elevation of each channel and the azimuth of each
  // column (rad). Channel j sits at -vfov/2 + j * vfov / (channels - 1) (0 for one channel);
  // column i at -hfov/2 + (i + 1/2) * hfov / azimuth_steps, counter-clockwise about +z from +x.
  std::vector<double> elevations_rad;
  std::vector<double> azimuths_rad;

  size_t size() const { return directions_sensor.size(); }
  size_t Index(int row, int col) const {
    return column_major ? static_cast<size_t>(col) * rows + row : static_cast<size_t>(row) * cols + col;
  }
};

/// The LiDAR pattern of resolved options (SensorOptions::Resolved(), a LiDAR model).
RayPattern MakeLidarPattern(const SensorOptions& resolved);

/// The pinhole depth-camera pattern of resolved options: rays through pixel centres,
/// fx = (width / 2) / tan(hfov / 2), fy = fx (square pixels) unless vertical_fov_deg is given.
RayPattern MakeDepthCameraPattern(const SensorOptions& resolved);

/// Sixteen rays cast together; lanes past `count` are padding (valid = 0). 64-byte aligned so a
/// packet's direction arrays can be copied straight into an RTCRayHit16.
struct alignas(64) RayPacket16 {
  float dx[16];
  float dy[16];
  float dz[16];
  int valid[16];       // -1 for a ray, 0 for padding (Embree's convention)
  uint32_t index[16];  // ray index of each lane
  int count = 0;
};

/// Groups the pattern into tiles of tile_rows x tile_cols neighbouring rays (tile_rows * tile_cols
/// = 16), visiting tiles in the pattern's scan order; edge tiles are partly padded.
std::vector<RayPacket16> MakePackets(const RayPattern& pattern, int tile_rows, int tile_cols);

/// The tile shape (rows, cols) among 1x16, 2x8, 4x4, 8x2, 16x1 whose tiles have the smallest mean
/// angular diameter (so that a packet's rays stay together through the BVH).
std::pair<int, int> ChooseTile(const RayPattern& pattern);

}  // namespace cb::sensor
