// Packed voxel keys: an OcTreeKey (three 16-bit coordinates at the tree's leaf depth) as one
// 64-bit integer, for hash sets and sorted lists of voxels. Two packings, for two orders:
//   - PackKey (k0 | k1 << 16 | k2 << 32): the tie-break order of every planner's voxel sets;
//   - PackKeyXMajor (k0 << 32 | k1 << 16 | k2): x-major, the order the mission hands the
//     controller a scan's obstacle voxels in (sorted codes, lexicographic by x, y, z).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>
// After the standard headers: OcTreeKey.h uses uint16_t, size_t and std::vector without including them.
#include <octomap/OcTreeKey.h>

namespace cb::mapping {

inline uint64_t PackKey(const octomap::OcTreeKey& k) {
  return uint64_t{k[0]} | (uint64_t{k[1]} << 16) | (uint64_t{k[2]} << 32);
}
inline octomap::OcTreeKey UnpackKey(uint64_t p) {
  return octomap::OcTreeKey(static_cast<uint16_t>(p & 0xFFFF), static_cast<uint16_t>((p >> 16) & 0xFFFF),
                            static_cast<uint16_t>((p >> 32) & 0xFFFF));
}

inline uint64_t PackKeyXMajor(int k0, int k1, int k2) {
  return (uint64_t(k0) << 32) | (uint64_t(k1) << 16) | uint64_t(k2);
}
inline octomap::OcTreeKey UnpackKeyXMajor(uint64_t code) {
  return octomap::OcTreeKey(static_cast<uint16_t>(code >> 32), static_cast<uint16_t>(code >> 16),
                            static_cast<uint16_t>(code));
}

}  // namespace cb::mapping
