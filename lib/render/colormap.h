// The two colour maps of the snapshots: viridis (occupied voxels by height; perceptually uniform)
// and a blue-magenta-red-yellow ramp for time along the trajectory, chosen to stand out against
// viridis. Piecewise-linear through a few control points; not matplotlib's exact tables.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace cb::render {

using Rgb = std::array<float, 3>;

namespace detail {
template <size_t N>
Rgb Ramp(const std::array<Rgb, N>& stops, double s) {
  if (!(s >= 0.0)) s = 0.0;  // NaN too
  if (s > 1.0) s = 1.0;
  const double x = s * (N - 1);
  const size_t i = std::min<size_t>(static_cast<size_t>(x), N - 2);
  const float f = static_cast<float>(x - i);
  Rgb out;
  for (int c = 0; c < 3; ++c) out[c] = stops[i][c] + f * (stops[i + 1][c] - stops[i][c]);
  return out;
}
}  // namespace detail

/// Viridis at s in [0, 1] (clamped).
inline Rgb Viridis(double s) {
  static constexpr std::array<Rgb, 9> kStops = {{{0.267f, 0.005f, 0.329f},
                                                 {0.283f, 0.141f, 0.458f},
                                                 {0.254f, 0.265f, 0.530f},
                                                 {0.207f, 0.372f, 0.553f},
                                                 {0.164f, 0.471f, 0.558f},
                                                 {0.128f, 0.567f, 0.551f},
                                                 {0.135f, 0.659f, 0.518f},
                                                 {0.478f, 0.821f, 0.318f},
                                                 {0.993f, 0.906f, 0.144f}}};
  return detail::Ramp(kStops, s);
}

/// Time ramp at s in [0, 1] (clamped): blue, magenta, red, orange-yellow.
inline Rgb TimeRamp(double s) {
  static constexpr std::array<Rgb, 4> kStops = {
      {{0.10f, 0.35f, 1.00f}, {0.90f, 0.10f, 0.90f}, {1.00f, 0.10f, 0.10f}, {1.00f, 0.85f, 0.00f}}};
  return detail::Ramp(kStops, s);
}

}  // namespace cb::render
