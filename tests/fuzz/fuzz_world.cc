// libFuzzer target: the world-file reader (world/world.h) on arbitrary YAML. The world file sits in
// a scratch directory beside small closed-box meshes named like the committed ones
// (small_cave.ply, paper_cave.ply, multilevel_cave.ply, tile.obj), so that the reader gets past
// its mesh references and its own checks (poses, bounds, start) are exercised, not assimp on
// 200k triangles. Contract: bad input throws cb::InputError; a world that loads has a start inside
// its bounds and bounds with volume.
#include <cstdint>
#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "fuzz_util.h"
#include "world/mesh_io.h"
#include "world/world.h"

namespace {

cb::world::TriangleMesh Box(float lo, float hi) {
  cb::world::TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back((i & 1) ? hi : lo, (i & 2) ? hi : lo, (i & 4) ? hi : lo);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const auto& dir = cb::fuzz::ScratchDir();
  for (const char* name : {"small_cave.ply", "paper_cave.ply", "multilevel_cave.ply"})
    cb::world::SaveMeshPly(Box(0.0f, 20.0f), (dir / name).string());
  std::ofstream(dir / "tile.obj") << "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / "world.yaml").string();
  cb::fuzz::WriteInput(path, data, size);
  try {
    const cb::world::World w = cb::world::LoadWorld(path);
    if (!w.bounds.Contains(w.start.position())) std::abort();
    if ((w.bounds.max.array() <= w.bounds.min.array()).any()) std::abort();
    if (w.mesh.triangles.empty()) std::abort();
  } catch (const cb::InputError&) {
  }
  return 0;
}
