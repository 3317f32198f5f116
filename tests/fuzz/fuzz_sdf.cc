// libFuzzer target: the Gazebo SDF importer (world/sdf_import.h) on arbitrary XML. The world file
// sits in a scratch directory beside a model path holding one model (models/tile/model.sdf, a link
// with a collision mesh and a box) and a small OBJ, so that includes, meshes, nested poses, <state>
// blocks and primitives are reached, not only the XML parser. Contract: bad input throws
// cb::InputError; a world that parses has finite poses, and every primitive it holds meshes into
// finite triangles or throws cb::InputError.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "fuzz_util.h"
#include "world/sdf_import.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  namespace fs = std::filesystem;
  const fs::path& dir = cb::fuzz::ScratchDir();
  fs::create_directories(dir / "models" / "tile");
  std::ofstream(dir / "box.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  std::ofstream(dir / "models" / "tile" / "tile.obj") << "v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n";
  std::ofstream(dir / "models" / "tile" / "model.sdf")
      << "<?xml version='1.0'?>\n<sdf version='1.6'><model name='tile'><pose>1 2 3 0 0 1.57</pose>"
         "<link name='link'><pose>0 0 0 1.5708 0 0</pose><collision name='c'><geometry><mesh>"
         "<uri>model://tile/tile.obj</uri><scale>0.5 0.5 0.5</scale></mesh></geometry></collision>"
         "<collision name='b'><geometry><box><size>1 2 3</size></box></geometry></collision></link>"
         "</model></sdf>\n";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = (cb::fuzz::ScratchDir() / "world.sdf").string();
  cb::fuzz::WriteInput(path, data, size);
  cb::world::SdfImportOptions options;
  options.model_paths = {(cb::fuzz::ScratchDir() / "models").string()};
  options.ground_planes = true;
  try {
    const cb::world::SdfWorld w = cb::world::ParseSdfWorld(path, options);
    for (const auto& g : w.geometries) {
      if (!g.T_world_geometry.matrix().allFinite()) std::abort();
      if (g.kind == cb::world::SdfGeometry::Kind::kMesh) continue;
      try {
        const cb::world::TriangleMesh m = cb::world::PrimitiveMesh(g, 10.0);
        for (const auto& v : m.vertices)
          if (!v.allFinite()) std::abort();
      } catch (const cb::InputError&) {
      }
    }
  } catch (const cb::InputError&) {
  }
  return 0;
}
