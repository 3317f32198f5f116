#include "world/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <bit>
#include <unordered_map>
#include <cctype>
#include <charconv>
#include <cstring>
#include <sstream>
#include <vector>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb::world {

namespace {

// COLLADA requires a count attribute on every <..._array> element; assimp 5.2 dereferences a null
// pointer when a <float_array> lacks it (found by tests/fuzz/fuzz_mesh_dae), so DAE text is checked
// for that first. Throws InputError naming the file.
void ValidateDae(const std::string& path) {
  std::string data;
  try {
    data = ReadFile(path);
  } catch (const InputError&) {
    throw InputError(path, "", "cannot read mesh file");
  }
  // The count must also be what it claims, the number of values in the array: assimp 5.2 takes a
  // count that is no number ("*2") as 0 and then reads through a null pointer (a segfault, found by
  // tests/fuzz/fuzz_mesh_dae).
  for (const char* tag : {"<float_array", "<int_array", "<bool_array", "<Name_array", "<IDREF_array"}) {
    const std::string name = tag + 1;
    for (size_t at = data.find(tag); at != std::string::npos; at = data.find(tag, at + 1)) {
      const size_t close = data.find('>', at);
      const std::string open = data.substr(at, close == std::string::npos ? std::string::npos : close - at);
      size_t c = std::string::npos;
      for (const char* key : {" count=", "\tcount=", "\ncount=", "\rcount="})
        if (c == std::string::npos) c = open.find(key);
      if (c == std::string::npos)
        throw InputError(path, "", "COLLADA " + name + " element without its count attribute");
      if (close == std::string::npos) break;  // not XML: assimp's parser refuses it
      const size_t q = c + 7;                 // the quote after count=
      const size_t q_end = q < open.size() ? open.find(open[q], q + 1) : std::string::npos;
      const std::string value = q_end == std::string::npos ? "" : open.substr(q + 1, q_end - q - 1);
      const bool digits = !value.empty() && value.size() < 10 &&
                          std::all_of(value.begin(), value.end(), [](unsigned char ch) { return std::isdigit(ch); });
      size_t values = 0;
      if (open.back() != '/') {
        const size_t end = data.find("</" + name, close);
        std::istringstream text(data.substr(close + 1, end == std::string::npos ? std::string::npos : end - close - 1));
        for (std::string v; text >> v;) ++values;
      }
      if (!digits || std::stoul(value) != values || values == 0)
        throw InputError(path, "",
                         "COLLADA " + name + ": expected count to be the number of values (" + std::to_string(values) +
                             "), got count=\"" + value + "\"");
    }
  }
  {
    // A truncated document: the root element is never closed.
    size_t end = data.size();
    while (end > 0 && std::isspace(static_cast<unsigned char>(data[end - 1]))) --end;
    static const std::string kClose = "</COLLADA>";
    if (end < kClose.size() || data.compare(end - kClose.size(), kClose.size(), kClose) != 0)
      throw InputError(path, "", "COLLADA file truncated: it does not end with </COLLADA>");
  }
  // A primitive's <p> holds vertex indices: integers separated by whitespace. Assimp 5.2 reads it
  // with a loop that stops only at the end of the text and does not advance on any other character,
  // so one stray letter ("1R0") makes it append indices until memory runs out (a hang, found by
  // tests/fuzz/fuzz_mesh_dae). The raw text between <p> and </p> must therefore be digits, signs
  // and XML whitespace only; that also refuses entities, CDATA and comments there, which assimp
  // would expand or cut short.
  size_t index_list = 0;
  for (size_t at = data.find("<p"); at != std::string::npos; at = data.find("<p", at + 2)) {
    const size_t after = at + 2;
    if (after >= data.size()) break;
    const char c = data[after];
    if (c != '>' && c != ' ' && c != '\t' && c != '\n' && c != '\r' && c != '/') continue;  // <param>, <polylist>...
    ++index_list;
    const size_t open_end = data.find('>', after);
    if (open_end == std::string::npos) break;  // not XML: assimp's parser refuses it
    if (data[open_end - 1] == '/') continue;   // <p/>: no indices
    const size_t close = data.find("</p>", open_end + 1);
    const size_t stop = close == std::string::npos ? data.size() : close;
    for (size_t i = open_end + 1; i < stop; ++i) {
      const unsigned char ch = static_cast<unsigned char>(data[i]);
      if (std::isdigit(ch) || ch == '-' || ch == '+' || ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r') continue;
      const std::string shown = std::isprint(ch) ? std::string(1, static_cast<char>(ch)) : "byte " + std::to_string(ch);
      throw InputError(path, "",
                       "COLLADA <p> element " + std::to_string(index_list) +
                           ": expected vertex indices (integers separated by whitespace), got '" + shown +
                           "' at byte " + std::to_string(i));
    }
  }
}

// A file cut short (a copy interrupted, a disk full) must not load as the part that is there: the
// ground truth and the flight would change without a word. The formats without counts are
// checked for their end: an OBJ's last line ends with a newline (a cut leaves half a line: half a
// face, or half a number that still parses), a COLLADA document ends with its closing </COLLADA>,
// an ASCII STL with endsolid. Formats with counts (binary STL, PLY) are checked against them.
void ValidateObj(const std::string& path, const std::string& data) {
  if (data.empty()) throw InputError(path, "", "empty OBJ file");
  if (data.back() != '\n')
    throw InputError(path, "",
                     "OBJ file truncated: its last line has no line end (the file was cut in the middle "
                     "of a line; an OBJ file ends with a newline)");
  // Faces: at least three vertex references, each naming a vertex defined before it (OBJ indices
  // are 1-based; negative ones count back from the last vertex).
  long long vertices = 0, line_no = 0;
  std::istringstream in(data);
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.size() >= 2 && line[0] == 'v' && (line[1] == ' ' || line[1] == '\t')) ++vertices;
    if (line.size() < 2 || line[0] != 'f' || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream ls(line.substr(2));
    int refs = 0;
    for (std::string ref; ls >> ref;) {
      long long idx = 0;
      const auto r = std::from_chars(ref.data(), ref.data() + ref.size(), idx);
      if (r.ec != std::errc() || idx == 0 || (idx > 0 && idx > vertices) || (idx < 0 && -idx > vertices))
        throw InputError(path, "",
                         "OBJ line " + std::to_string(line_no) + ": face vertex '" + ref +
                             "' does not name one of the " + std::to_string(vertices) + " vertices defined before it");
      ++refs;
    }
    if (refs < 3)
      throw InputError(path, "",
                       "OBJ line " + std::to_string(line_no) + ": a face of " + std::to_string(refs) +
                           " vertices, expected at least 3");
  }
}

void ValidateStl(const std::string& path, const std::string& data) {
  // Binary: an 80-byte header, a 32-bit little-endian triangle count, 50 bytes per triangle. A
  // file whose size matches its count is binary even when its header starts with "solid".
  if (data.size() >= 84) {
    uint32_t count = 0;
    std::memcpy(&count, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * count) return;
  }
  if (data.compare(0, 5, "solid") != 0) {
    const uint64_t have = data.size() >= 84 ? (data.size() - 84) / 50 : 0;
    uint32_t count = 0;
    if (data.size() >= 84) std::memcpy(&count, data.data() + 80, 4);
    throw InputError(path, "",
                     "binary STL file truncated or padded: " + std::to_string(data.size()) +
                         " bytes, expected 84 + 50 x " + std::to_string(count) + " triangles (room for " +
                         std::to_string(have) + ")");
  }
  const size_t last = data.rfind("endsolid");
  const size_t last_facet = data.rfind("endfacet");
  if (last == std::string::npos || (last_facet != std::string::npos && last_facet > last) ||
      data.find("facet", last) != std::string::npos)
    throw InputError(path, "", "ASCII STL file truncated: it does not end with 'endsolid'");
}

// Assimp 5.2 reads past the end of a truncated binary PLY (a segfault, not an error) and lets face
// indices beyond the vertex count through, so PLY files are walked here first: the header's
// elements and properties, then every record, checking that the data is all there and that face
// indices name existing vertices. A face of fewer than 3 indices is refused too: assimp's
// triangulation aborts the process on one (an ai_assert, found by tests/fuzz/fuzz_mesh_ply).
// Throws InputError naming the file.
void ValidatePly(const std::string& path) {
  std::string data;
  try {
    data = ReadFile(path);
  } catch (const InputError&) {
    throw InputError(path, "", "cannot read mesh file");
  }
  // The first line of a PLY is "ply". Assimp takes other spellings ("plY") for one and then reads
  // out of bounds (found by tests/fuzz/fuzz_mesh_ply), so a .ply without it is refused here.
  if (data.compare(0, 4, "ply\n") != 0 && data.compare(0, 5, "ply\r\n") != 0)
    throw InputError(path, "", "not a PLY file: the first line is not 'ply'");
  // The header ends with a line that is "end_header" alone. Found anywhere else ("property list
  // uchar int vertex_indices\tend_header"), the word ends this check's header where assimp's does
  // not, and assimp then reads its binary body from another offset, out of bounds (a segfault,
  // found by tests/fuzz/fuzz_mesh_ply).
  const size_t marker = data.find("\nend_header");
  if (marker == std::string::npos) throw InputError(path, "", "PLY header has no end_header line");
  const size_t end = marker + 1;
  std::istringstream header(data.substr(0, end));
  const size_t body = data.find('\n', end);
  if (body == std::string::npos) throw InputError(path, "", "PLY file ends after its header");
  const std::string end_line = data.substr(end, body - end);
  if (end_line != "end_header" && end_line != "end_header\r")
    throw InputError(path, "", "PLY header: the line ending it is '" + end_line + "', expected 'end_header' alone");
  struct Prop {
    int size = 0, count_size = 0;  // count_size > 0: a list
    std::string name;
  };
  struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Prop> props;
  };
  auto type_size = [&](const std::string& t) {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    throw InputError(path, "", "PLY header: unknown property type '" + t + "'");
  };
  std::vector<Element> elements;
  bool binary = false, big_endian = false, have_format = false;
  std::string line;
  while (std::getline(header, line)) {
    // A control byte inside a header line (a carriage return before the last byte, a vertical
    // tab...) separates words for this parser but not for assimp's, which then reads another
    // header than this check did and aborts in its post-processing ("property float\ry", found by
    // tests/fuzz/fuzz_mesh_ply). Only tabs, and a carriage return ending the line, are allowed.
    for (size_t i = 0; i < line.size(); ++i) {
      const unsigned char c = static_cast<unsigned char>(line[i]);
      if (c < 0x20 && c != '\t' && !(c == '\r' && i + 1 == line.size()))
        throw InputError(path, "", "PLY header: control character in line '" + line.substr(0, i) + "'");
    }
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string f;
      ls >> f;
      if (f != "ascii" && f != "binary_little_endian" && f != "binary_big_endian")
        throw InputError(path, "", "PLY header: unknown format '" + f + "'");
      have_format = true;
      binary = f != "ascii";
      big_endian = f == "binary_big_endian";
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls) throw InputError(path, "", "PLY header: malformed line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(path, "", "PLY header: property before any element");
      std::string t;
      ls >> t;
      Prop p;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it;
        p.count_size = type_size(ct);
        p.size = type_size(it);
      } else {
        p.size = type_size(t);
      }
      ls >> p.name;
      elements.back().props.push_back(p);
    } else if (!word.empty() && word != "ply" && word != "comment" && word != "obj_info") {
      // Only these header lines exist in PLY; assimp hangs on some others (tests/fuzz/open).
      throw InputError(path, "", "PLY header: unknown line '" + line + "'");
    }
  }
  // What a triangle mesh needs (assimp loops forever on a PLY whose vertices have no properties,
  // found by tests/fuzz/fuzz_mesh_ply): a format, vertices with x, y, z, and faces with a list.
  if (!have_format) throw InputError(path, "", "PLY header has no format line");
  const auto element = [&](const std::string& name) -> const Element* {
    for (const Element& e : elements)
      if (e.name == name) return &e;
    return nullptr;
  };
  const Element* vertex = element("vertex");
  if (!vertex) throw InputError(path, "", "PLY header declares no vertex element");
  for (const char* axis : {"x", "y", "z"})
    if (std::none_of(vertex->props.begin(), vertex->props.end(),
                     [&](const Prop& p) { return p.name == axis && p.count_size == 0; }))
      throw InputError(path, "", std::string("PLY vertex element has no scalar property '") + axis + "'");
  // The face list must carry one of the names assimp reads indices from: with any other list name
  // assimp 5.2 builds faces without indices and then reads through a null pointer (a segfault,
  // found by tests/fuzz/fuzz_mesh_ply).
  const Element* face = element("face");
  if (!face || std::none_of(face->props.begin(), face->props.end(), [](const Prop& p) {
        return p.count_size > 0 && (p.name == "vertex_indices" || p.name == "vertex_index");
      }))
    throw InputError(path, "",
                     "mesh file contains no triangles (expected a PLY face element with a list "
                     "property named vertex_indices or vertex_index)");
  uint64_t num_vertices = 0;
  for (const Element& e : elements)
    if (e.name == "vertex") num_vertices = e.count;
  auto check_face_size = [&](uint64_t items, uint64_t record) {
    if (items < 3)
      throw InputError(path, "",
                       "PLY face " + std::to_string(record) + " has " + std::to_string(items) +
                           " vertex indices, expected at least 3");
  };
  auto check_index = [&](int64_t idx, uint64_t record) {
    if (idx < 0 || static_cast<uint64_t>(idx) >= num_vertices)
      throw InputError(path, "",
                       "PLY face " + std::to_string(record) + " references vertex " + std::to_string(idx) + " of " +
                           std::to_string(num_vertices));
  };
  if (!binary) {
    // Cut in the middle of its last number, an ASCII file still parses (index 12 read as 1).
    if (data.back() != '\n')
      throw InputError(path, "",
                       "PLY file truncated: its last line has no line end (the file was cut in the middle "
                       "of a line)");
    std::istringstream in(data.substr(body + 1));
    for (const Element& e : elements)
      for (uint64_t r = 0; r < e.count; ++r)
        for (const Prop& p : e.props) {
          double v = 0;
          if (!(in >> v)) throw InputError(path, "", "PLY data truncated in element '" + e.name + "'");
          if (p.count_size == 0) continue;
          // A list length or an index that is not a whole number in range is refused before any
          // conversion to an integer (out of range, that conversion is undefined behaviour).
          if (!(v >= 0 && v <= (1 << 20) && v == std::floor(v)))
            throw InputError(path, "",
                             "PLY element '" + e.name + "' record " + std::to_string(r) +
                                 ": list length is not an integer in [0, 1048576]");
          const auto items = static_cast<int64_t>(v);
          if (e.name == "face") check_face_size(static_cast<uint64_t>(items), r);
          for (int64_t i = 0; i < items; ++i) {
            double idx = 0;
            if (!(in >> idx)) throw InputError(path, "", "PLY data truncated in element '" + e.name + "'");
            if (e.name != "face") continue;
            if (!(idx >= 0 && idx < static_cast<double>(num_vertices) && idx == std::floor(idx)))
              throw InputError(path, "",
                               "PLY face " + std::to_string(r) + " references vertex " + std::to_string(idx) + " of " +
                                   std::to_string(num_vertices));
          }
        }
    return;
  }
  size_t pos = body + 1;
  const size_t n = data.size();
  auto read_count = [&](int bytes) -> uint64_t {
    uint64_t v = 0;
    for (int b = 0; b < bytes; ++b) {
      const auto byte = static_cast<unsigned char>(data[pos + (big_endian ? b : bytes - 1 - b)]);
      v = (v << 8) | byte;
    }
    return v;
  };
  for (const Element& e : elements) {
    for (uint64_t r = 0; r < e.count; ++r)
      for (const Prop& p : e.props) {
        if (p.count_size > 0) {
          if (pos + p.count_size > n) throw InputError(path, "", "PLY data truncated in element '" + e.name + "'");
          const uint64_t items = read_count(p.count_size);
          pos += p.count_size;
          if (e.name == "face") check_face_size(items, r);
          if (items > (n - pos) / p.size) throw InputError(path, "", "PLY data truncated in element '" + e.name + "'");
          for (uint64_t i = 0; i < items; ++i, pos += p.size) {
            if (e.name != "face") continue;
            const uint64_t raw = read_count(p.size);
            // Sign-extend: index types are int or uint; a negative int is out of range either way.
            const int64_t idx =
                p.size == 4 ? static_cast<int64_t>(static_cast<int32_t>(raw)) : static_cast<int64_t>(raw);
            check_index(idx, r);
          }
        } else {
          if (pos + p.size > n) throw InputError(path, "", "PLY data truncated in element '" + e.name + "'");
          pos += p.size;
        }
      }
  }
}

// Joins vertices at bit-identical positions (assimp's JoinIdenticalVertices keeps vertices whose
// normals differ apart, so an STL's per-facet corners would stay split). First occurrence wins,
// so the order is deterministic.
void Weld(TriangleMesh* m) {
  struct Hash {
    size_t operator()(const std::array<uint32_t, 3>& k) const {
      return std::hash<uint64_t>()((uint64_t{k[0]} * 0x9E3779B97F4A7C15ull) ^ (uint64_t{k[1]} << 21) ^ k[2]);
    }
  };
  std::unordered_map<std::array<uint32_t, 3>, int, Hash> index;
  std::vector<int> remap(m->vertices.size());
  std::vector<Vec3f> kept;
  for (size_t i = 0; i < m->vertices.size(); ++i) {
    const Vec3f& v = m->vertices[i];
    // +0.0f turns -0 into +0 so the two zeros weld.
    const std::array<uint32_t, 3> key = {std::bit_cast<uint32_t>(v.x() + 0.0f), std::bit_cast<uint32_t>(v.y() + 0.0f),
                                         std::bit_cast<uint32_t>(v.z() + 0.0f)};
    auto [it, fresh] = index.emplace(key, static_cast<int>(kept.size()));
    if (fresh) kept.push_back(v);
    remap[i] = it->second;
  }
  for (auto& t : m->triangles)
    for (int k = 0; k < 3; ++k) t[k] = remap[t[k]];
  m->vertices = std::move(kept);
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "mesh file not found");
  if (!(options.scale > 0.0))
    throw InputError(path, "scale", "expected a number > 0 (got " + std::to_string(options.scale) + ")");
  if (options.up_axis != "z" && options.up_axis != "y")
    throw InputError(path, "up_axis", "expected one of z, y (got '" + options.up_axis + "')");

  {
    std::string ext = std::filesystem::path(path).extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".ply") ValidatePly(path);
    if (ext == ".dae") ValidateDae(path);
    if (ext == ".obj" || ext == ".stl") {
      std::string data;
      try {
        data = ReadFile(path);
      } catch (const InputError&) {
        throw InputError(path, "", "cannot read mesh file");
      }
      if (ext == ".obj")
        ValidateObj(path, data);
      else
        ValidateStl(path, data);
    }
  }
  Assimp::Importer importer;
  // Take the DAE's coordinates as written: MeshLoadOptions::up_axis is the one source of truth.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Drop points and lines after triangulation (SortByPType with this mask removes them).
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags =
      aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType | aiProcess_PreTransformVertices;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw InputError(path, "", std::string("cannot read mesh: ") + importer.GetErrorString());

  const float s = static_cast<float>(options.scale);
  const bool y_up = options.up_axis == "y";
  TriangleMesh out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      if (y_up)
        out.vertices.emplace_back(s * v.x, -s * v.z, s * v.y);
      else
        out.vertices.emplace_back(s * v.x, s * v.y, s * v.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw InputError(path, "",
                           "face " + std::to_string(f) + " references vertex " + std::to_string(face.mIndices[k]) +
                               " of " + std::to_string(mesh->mNumVertices));
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  if (out.triangles.empty()) throw InputError(path, "", "mesh file contains no triangles");
  Weld(&out);
  for (const auto& v : out.vertices)
    if (!v.allFinite()) throw InputError(path, "", "mesh has a non-finite vertex coordinate");
  return out;
}

void SaveMeshPly(const TriangleMesh& mesh, const std::string& path) {
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment cavebench world mesh (m, Z up)\n";
  header += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  std::string data = header;
  data.reserve(header.size() + mesh.vertices.size() * 12 + mesh.triangles.size() * 13);
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  auto put = [&data](const void* p, size_t n) { data.append(static_cast<const char*>(p), n); };
  for (const auto& v : mesh.vertices) {
    const float xyz[3] = {v.x(), v.y(), v.z()};
    put(xyz, sizeof xyz);
  }
  for (const auto& t : mesh.triangles) {
    const unsigned char n = 3;
    const int32_t idx[3] = {t[0], t[1], t[2]};
    put(&n, 1);
    put(idx, sizeof idx);
  }
  WriteFileAtomic(path, data);
}

double SignedVolume(const TriangleMesh& mesh) {
  double six_v = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
               c = mesh.vertices[t[2]].cast<double>();
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

}  // namespace cb::world
