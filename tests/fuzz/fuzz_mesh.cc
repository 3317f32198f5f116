// libFuzzer target: the mesh loader (world/mesh_io.h, assimp behind it) on arbitrary bytes saved
// with one extension (CAVEBENCH_FUZZ_MESH_EXT, one binary per format: .obj, .ply, .stl, .dae).
// Contract: a bad file throws cb::InputError; anything else (a crash, another exception, a sanitizer
// report, a hang) is a finding. A mesh that loads must satisfy what LoadMesh promises: at least one
// triangle, every index naming a vertex, every coordinate finite.
#include <cstdint>
#include <cstdlib>

#include "core/error.h"
#include "fuzz_util.h"
#include "world/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / ("input" CAVEBENCH_FUZZ_MESH_EXT)).string();
  cb::fuzz::WriteInput(path, data, size);
  try {
    for (const char* up : {"z", "y"}) {
      cb::world::MeshLoadOptions o;
      o.up_axis = up;
      const cb::world::TriangleMesh m = cb::world::LoadMesh(path, o);
      if (m.triangles.empty()) std::abort();
      const int n = static_cast<int>(m.vertices.size());
      for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k)
          if (t[k] < 0 || t[k] >= n) std::abort();
      for (const auto& v : m.vertices)
        if (!v.allFinite()) std::abort();
    }
  } catch (const cb::InputError&) {
  }
  return 0;
}
