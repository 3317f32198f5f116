// Internal to the mapping module: the voxel arithmetic of the scan update's hot loop (the rays'
// tails, MapOptions::ray_tail_voxels), without OctoMap's per-call setup. Header-only so the test
// can check it against brute force; not a public API.
//   - KeyOf: OctoMap's coordToKeyChecked (floor(coordinate / resolution) + 2^15, the same double
//     arithmetic), without the libm floor call;
//   - WalkSegment: Amanatides and Woo's traversal of the voxels a segment crosses, bounded by the
//     integer distance between its end keys, so it always arrives in b's voxel after exactly
//     |kb - ka|_1 steps (no length test, no overshoot), and reports each step as (axis, +-1) so the
//     caller can move a dense-grid index instead of recomputing it from a key.
#pragma once

#include <cmath>
#include <limits>

namespace cb::mapping::voxel {

constexpr int kMaxVal = 32768;  // octomap's tree_max_val at depth 16

/// floor(x) for |x| < 2^31 (truncation, one down for a negative non-integer): std::floor exactly.
inline int FloorToInt(double x) {
  const int i = static_cast<int>(x);
  return i - (static_cast<double>(i) > x ? 1 : 0);
}

/// The key of one coordinate as octomap::OcTreeBaseImpl::coordToKeyChecked computes it
/// (`inv` = 1 / resolution, in double); false outside the tree's range.
inline bool KeyOf(double inv, float coordinate, int* key) {
  const double y = inv * static_cast<double>(coordinate);
  if (!(y >= -static_cast<double>(kMaxVal) && y < static_cast<double>(kMaxVal))) return false;
  *key = FloorToInt(y) + kMaxVal;
  return true;
}

namespace detail {
// The walk itself; with kButLast the last step (the one that enters kb's voxel) is not taken.
template <bool kButLast, class Step>
inline void Walk(const double a[3], const double b[3], const int ka[3], const int kb[3], double res, Step&& step) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int remaining[3], sign[3];
  double t_max[3], t_delta[3];
  int n = 0;
  // Without branches on the axes' directions (whether an axis moves at all is data, and a
  // mispredicted branch costs more than the division it would save). The segment as
  // a + s (b - a), s in [0, 1]: on a moving axis, the parameter of the first border crossed and
  // the parameter distance between borders; an axis whose keys agree never has the nearest border
  // (t = infinity) and never moves (t_delta = 0; its division, by a possibly zero length, unused).
  for (int i = 0; i < 3; ++i) {
    const int dk = kb[i] - ka[i];
    const double inv_d = 1.0 / (b[i] - a[i]);
    sign[i] = (dk > 0) - (dk < 0);
    remaining[i] = dk > 0 ? dk : -dk;
    const double border = (static_cast<double>(ka[i] - kMaxVal) + (dk > 0 ? 1.0 : 0.0)) * res;
    const double t_first = (border - a[i]) * inv_d;
    const double t_step = res * std::abs(inv_d);
    t_max[i] = dk == 0 ? kInf : t_first;
    t_delta[i] = dk == 0 ? 0.0 : t_step;
    n += remaining[i];
  }
  if (kButLast) --n;
  // The loop state in scalars rather than arrays indexed by the axis, so that it stays in
  // registers (an indexed array lives in memory, and every step would wait on a store and a load).
  double t0 = t_max[0], t1 = t_max[1], t2 = t_max[2];
  int r0 = remaining[0], r1 = remaining[1], r2 = remaining[2];
  for (; n > 0; --n) {
    // The axis of the nearest border, without branches (its choice is what a branch predictor
    // cannot learn): ties go to the lower axis but for 0 against 2, as the nested comparison
    // t0 < t1 ? (t0 < t2 ? 0 : 2) : (t1 < t2 ? 1 : 2) does.
    const int c01 = t0 < t1, c02 = t0 < t2, c12 = t1 < t2;
    const int axis = 2 - 2 * (c01 & c02) - ((c01 ^ 1) & c12);
    step(axis, sign[axis]);
    // The chosen axis moves on by one border, or to infinity once its steps are used up (also
    // without branches; an axis without steps has r = 0 and t = infinity throughout).
    const int s0 = axis == 0, s1 = axis == 1, s2 = axis == 2;
    r0 -= s0;
    r1 -= s1;
    r2 -= s2;
    t0 = r0 == 0 ? kInf : t0 + (s0 ? t_delta[0] : 0.0);
    t1 = r1 == 0 ? kInf : t1 + (s1 ? t_delta[1] : 0.0);
    t2 = r2 == 0 ? kInf : t2 + (s2 ? t_delta[2] : 0.0);
  }
}
}  // namespace detail

/// Walks the voxels the segment from a (in voxel ka) to b (in voxel kb) crosses, in order: a's
/// voxel is where the caller starts; `step(axis, sign)` is called once per voxel boundary crossed,
/// |kb - ka|_1 times, and the last call enters kb. So the voxels the caller is in before each call
/// are the segment's voxels except b's (none when ka == kb). ka and kb must be the keys of a and b
/// (KeyOf) at resolution `res`. An axis whose keys agree is never stepped; one whose steps are
/// used up is not stepped again, so floating-point ties cannot lead off the segment's box.
template <class Step>
inline void WalkSegment(const double a[3], const double b[3], const int ka[3], const int kb[3], double res,
                        Step&& step) {
  detail::Walk<false>(a, b, ka, kb, res, step);
}

/// WalkSegment without its last step: `step` is called |kb - ka|_1 - 1 times (never when
/// ka == kb), and the voxel after each call is one of the segment's voxels before b's. For a
/// caller that visits a's voxel, then the voxel after each call: the segment's voxels but b's,
/// without the step into b's that it would skip anyway.
template <class Step>
inline void WalkSegmentButLast(const double a[3], const double b[3], const int ka[3], const int kb[3], double res,
                               Step&& step) {
  detail::Walk<true>(a, b, ka, kb, res, step);
}

}  // namespace cb::mapping::voxel
