// Inputs the libFuzzer targets (tests/fuzz) found breaking the readers' contract, kept in
// tests/fuzz/regressions/<target>/ and fed to the reader in the normal suite: each must end in a
// cb::InputError (not a crash, an abort inside assimp, or a sanitizer report).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "world/mesh_io.h"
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

}  // namespace
}  // namespace cb::world
