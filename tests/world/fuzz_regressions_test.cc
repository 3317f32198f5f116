// Inputs the libFuzzer targets (tests/fuzz) found breaking the readers' contract, kept in
// tests/fuzz/regressions/<target>/ and fed to the reader in the normal suite: each must end in a
// cb::InputError (not a crash, an abort inside assimp, or a sanitizer report).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "world/mesh_io.h"
#include "world/sdf_import.h"
#include "world/world.h"
#include "test_meshes.h"
#include <fstream>

namespace cb::world {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Inputs(const std::string& target) {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(CAVEBENCH_SOURCE_DIR) / "tests" / "fuzz" / "regressions" / target;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path());
  return out;
}

TEST(FuzzRegressions, MeshInputsThrowInputError) {
  size_t n = 0;
  for (const char* target : {"fuzz_mesh_obj", "fuzz_mesh_ply", "fuzz_mesh_stl", "fuzz_mesh_dae"})
    for (const fs::path& p : Inputs(target)) {
      ++n;
      for (const char* up : {"z", "y"}) {
        MeshLoadOptions o;
        o.up_axis = up;
        EXPECT_THROW(LoadMesh(p.string(), o), InputError) << p;
      }
    }
  EXPECT_GE(n, 1u) << "no regression inputs found under tests/fuzz/regressions";
}

TEST(FuzzRegressions, WorldInputsThrowInputError) {
  // The fuzz target's directory: the world file beside meshes named like the committed ones.
  const fs::path dir = fs::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "world" / "fuzz_regressions";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* name : {"small_cave.ply", "paper_cave.ply", "multilevel_cave.ply"})
    SaveMeshPly(testing::BoxMesh(Vec3(0, 0, 0), Vec3(20, 20, 20)), (dir / name).string());
  std::ofstream(dir / "tile.obj") << "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  size_t n = 0;
  for (const fs::path& p : Inputs("fuzz_world")) {
    ++n;
    fs::copy_file(p, dir / "world.yaml", fs::copy_options::overwrite_existing);
    EXPECT_THROW(LoadWorld((dir / "world.yaml").string()), InputError) << p;
  }
  EXPECT_GE(n, 1u);
}

TEST(FuzzRegressions, SdfSeedsAndInputsParseOrThrowInputError) {
  // The fuzz_sdf target's directory: a model path with one model and a mesh beside the world.
  const fs::path dir = fs::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "world" / "fuzz_sdf";
  fs::remove_all(dir);
  fs::create_directories(dir / "models" / "tile");
  std::ofstream(dir / "box.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  std::ofstream(dir / "models" / "tile" / "tile.obj") << "v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n";
  std::ofstream(dir / "models" / "tile" / "model.sdf")
      << "<?xml version='1.0'?>\n<sdf version='1.6'><model name='tile'><link name='link'><collision name='c'>"
         "<geometry><mesh><uri>model://tile/tile.obj</uri></mesh></geometry></collision></link></model></sdf>\n";
  SdfImportOptions options;
  options.model_paths = {(dir / "models").string()};
  options.ground_planes = true;
  std::vector<fs::path> inputs = Inputs("fuzz_sdf");
  for (const auto& e : fs::directory_iterator(fs::path(CAVEBENCH_SOURCE_DIR) / "tests" / "fuzz" / "seeds" / "sdf"))
    inputs.push_back(e.path());
  size_t parsed = 0;
  for (const fs::path& p : inputs) {
    fs::copy_file(p, dir / "world.sdf", fs::copy_options::overwrite_existing);
    try {
      const SdfWorld w = ParseSdfWorld((dir / "world.sdf").string(), options);
      ++parsed;
      for (const auto& g : w.geometries) EXPECT_TRUE(g.T_world_geometry.matrix().allFinite()) << p;
    } catch (const InputError&) {
    }
  }
  // The seeds reach the importer's geometry, not only its XML errors: two of three parse (the
  // third includes a model that is missing).
  EXPECT_GE(parsed, 2u);
}

}  // namespace
}  // namespace cb::world
