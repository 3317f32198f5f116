#include "test_meshes.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

namespace cb::world::testing {

std::filesystem::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "world" /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

TriangleMesh BoxMesh(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1 ? hi : lo).x(), (i & 2 ? hi : lo).y(), (i & 4 ? hi : lo).z());
  // Faces as quads (outward CCW), split in two.
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

TriangleMesh IcoSphere(const Vec3& centre, double r, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.emplace_back(tri[0], a, c);
      g.emplace_back(tri[1], b, a);
      g.emplace_back(tri[2], c, b);
      g.emplace_back(a, b, c);
    }
    f = std::move(g);
  }
  TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back((centre + r * p).cast<float>());
  m.triangles = f;
  return m;
}

std::string ToObj(const TriangleMesh& m) {
  std::ostringstream s;
  s.precision(9);
  s << "# test mesh\n";
  for (const auto& v : m.vertices) s << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) s << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return s.str();
}

std::string ToPlyAscii(const TriangleMesh& m) {
  std::ostringstream s;
  s.precision(9);
  s << "ply\nformat ascii 1.0\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) s << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) s << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return s.str();
}

std::string ToStlAscii(const TriangleMesh& m) {
  std::ostringstream s;
  s.precision(9);
  s << "solid test\n";
  for (const auto& t : m.triangles) {
    const Vec3f a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const Vec3f n = (b - a).cross(c - a).normalized();
    s << " facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n  outer loop\n";
    for (const Vec3f& p : {a, b, c}) s << "   vertex " << p.x() << " " << p.y() << " " << p.z() << "\n";
    s << "  endloop\n endfacet\n";
  }
  s << "endsolid test\n";
  return s.str();
}

std::string ToDae(const TriangleMesh& m, const std::string& up_axis_tag) {
  std::ostringstream s;
  s.precision(9);
  s << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
    << " <asset><unit name=\"meter\" meter=\"1\"/><up_axis>" << up_axis_tag << "</up_axis></asset>\n"
    << " <library_geometries><geometry id=\"g\" name=\"g\"><mesh>\n"
    << "  <source id=\"g-pos\"><float_array id=\"g-pos-array\" count=\"" << 3 * m.vertices.size() << "\">";
  for (const auto& v : m.vertices) s << v.x() << " " << v.y() << " " << v.z() << " ";
  s << "</float_array>\n   <technique_common><accessor source=\"#g-pos-array\" count=\"" << m.vertices.size()
    << "\" stride=\"3\"><param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/>"
    << "<param name=\"Z\" type=\"float\"/></accessor></technique_common></source>\n"
    << "  <vertices id=\"g-vtx\"><input semantic=\"POSITION\" source=\"#g-pos\"/></vertices>\n"
    << "  <triangles count=\"" << m.triangles.size()
    << "\"><input semantic=\"VERTEX\" source=\"#g-vtx\" offset=\"0\"/><p>";
  for (const auto& t : m.triangles) s << t[0] << " " << t[1] << " " << t[2] << " ";
  s << "</p></triangles>\n </mesh></geometry></library_geometries>\n"
    << " <library_visual_scenes><visual_scene id=\"S\" name=\"S\"><node id=\"n\" name=\"n\">"
    << "<instance_geometry url=\"#g\"/></node></visual_scene></library_visual_scenes>\n"
    << " <scene><instance_visual_scene url=\"#S\"/></scene>\n</COLLADA>\n";
  return s.str();
}

}  // namespace cb::world::testing
