#include "render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/glext.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/log.h"
#include "render/colormap.h"

namespace cb::render {

namespace {

/// Interleaved vertex: position and colour, 16 bytes.
struct Vertex {
  float p[3];
  uint8_t c[4];
};
static_assert(sizeof(Vertex) == 16);

uint8_t ToByte(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

Vertex MakeVertex(const Vec3f& p, const Rgb& rgb, float shade) {
  return {{p.x(), p.y(), p.z()}, {ToByte(rgb[0] * shade), ToByte(rgb[1] * shade), ToByte(rgb[2] * shade), 255}};
}

// Fixed light direction (world frame): mostly from above, so floors are bright and walls darker.
const Vec3f kLight = Vec3f(0.35f, 0.55f, 1.0f).normalized();

void DrawVertices(GLenum mode, const std::vector<Vertex>& v) {
  if (v.empty()) return;
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, sizeof(Vertex), v[0].p);
  glColorPointer(4, GL_UNSIGNED_BYTE, sizeof(Vertex), v[0].c);
  glDrawArrays(mode, 0, static_cast<GLsizei>(v.size()));
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

// The six faces of a unit cube: outward normal and four corners (counter-clockwise seen from out).
struct CubeFace {
  Vec3f n;
  Vec3f c[4];
};
const CubeFace kCubeFaces[6] = {
    {{0, 0, 1}, {{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}}},
    {{0, 0, -1}, {{-1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {1, -1, -1}}},
    {{1, 0, 0}, {{1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1}}},
    {{-1, 0, 0}, {{-1, -1, -1}, {-1, -1, 1}, {-1, 1, 1}, {-1, 1, -1}}},
    {{0, 1, 0}, {{-1, 1, -1}, {-1, 1, 1}, {1, 1, 1}, {1, 1, -1}}},
    {{0, -1, 0}, {{-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1}}},
};

}  // namespace

std::vector<Voxel> OccupiedVoxels(const octomap::OcTree& tree) {
  std::vector<Voxel> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    out.push_back({Vec3(c.x(), c.y(), c.z()), it.getSize()});
  }
  return out;
}

double CutHeight(const Scene& scene, const RenderOptions& options) {
  if (!options.cut_ceiling) return std::numeric_limits<double>::infinity();
  if (std::isfinite(scene.cut_z_m)) return scene.cut_z_m;
  double top = -std::numeric_limits<double>::infinity();
  for (const Vec3& p : scene.trajectory) top = std::max(top, p.z());
  if (scene.has_start) top = std::max(top, scene.start.z());
  if (!std::isfinite(top)) return std::numeric_limits<double>::infinity();
  return top + options.ceiling_margin_m;
}

// ------------------------------------------------------------------------------------------------

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<uint8_t> buffer;
  int width = 0, height = 0;
  GLuint mesh_vbo = 0;
  GLsizei mesh_vertices = 0;

  void MakeCurrent(int w, int h) {
    if (w != width || h != height) {
      buffer.assign(static_cast<size_t>(w) * h * 4, 0);
      width = w;
      height = h;
    }
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw std::runtime_error("render: OSMesaMakeCurrent failed");
  }
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         0};
  impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->ctx) impl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!impl_->ctx) throw std::runtime_error("render: OSMesa could not create a context");
  impl_->MakeCurrent(1, 1);
}

Renderer::~Renderer() {
  if (!impl_ || !impl_->ctx) return;
  if (impl_->mesh_vbo) {
    OSMesaMakeCurrent(impl_->ctx, impl_->buffer.data(), GL_UNSIGNED_BYTE, impl_->width, impl_->height);
    glDeleteBuffers(1, &impl_->mesh_vbo);
  }
  OSMesaDestroyContext(impl_->ctx);
}

void Renderer::SetWorld(const world::World& world) {
  SetMesh(world.mesh, world.bounds.IsEmpty() ? world.mesh.Bounds() : world.bounds);
  has_start_ = true;
  start_ = world.start.position();
}

void Renderer::SetMesh(const world::TriangleMesh& mesh, const Aabb& bounds) {
  impl_->MakeCurrent(std::max(impl_->width, 1), std::max(impl_->height, 1));
  bounds_ = bounds;
  // Flat shading: three vertices per triangle, each with the face's colour. Two-sided (|n.l|):
  // meshes from files may be wound either way.
  std::vector<Vertex> v;
  v.reserve(mesh.triangles.size() * 3);
  const Rgb grey = {0.80f, 0.80f, 0.78f};
  for (const auto& t : mesh.triangles) {
    const Vec3f& a = mesh.vertices[t[0]];
    const Vec3f& b = mesh.vertices[t[1]];
    const Vec3f& c = mesh.vertices[t[2]];
    const Vec3f n = (b - a).cross(c - a);
    const float len = n.norm();
    const float shade = 0.30f + 0.70f * (len > 0 ? std::abs(n.dot(kLight)) / len : 0.0f);
    v.push_back(MakeVertex(a, grey, shade));
    v.push_back(MakeVertex(b, grey, shade));
    v.push_back(MakeVertex(c, grey, shade));
  }
  if (!impl_->mesh_vbo) glGenBuffers(1, &impl_->mesh_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, impl_->mesh_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(Vertex)), v.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  impl_->mesh_vertices = static_cast<GLsizei>(v.size());
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: uploading the mesh failed (GL error " + std::to_string(err) + ")");
}

Image Renderer::Render(const Scene& scene, View view, const RenderOptions& options) {
  const int w = options.width_px, h = options.height_px;
  impl_->MakeCurrent(w, h);
  const Aabb bounds = bounds_.IsEmpty() ? Aabb{Vec3(-10, -10, -5), Vec3(10, 10, 5)} : bounds_;
  last_camera_ = view == View::kTop
                     ? TopCamera(bounds, w, h)
                     : PerspectiveCamera(bounds, w, h, options.azimuth_deg, options.elevation_deg, options.fov_deg);
  const Camera& cam = last_camera_;
  const Vec3 eye = cam.view.inverse().block<3, 1>(0, 3);

  glViewport(0, 0, w, h);
  glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glDisable(GL_LIGHTING);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4f proj = cam.projection.cast<float>();
  glLoadMatrixf(proj.data());
  glMatrixMode(GL_MODELVIEW);
  const Eigen::Matrix4f mv = cam.view.cast<float>();
  glLoadMatrixf(mv.data());

  // Ceiling cut: keep z <= cut. The plane is given in world coordinates (it is transformed by the
  // modelview current at this call, which is the world-to-eye matrix).
  const double cut = CutHeight(scene, options);
  if (std::isfinite(cut)) {
    const GLdouble plane[4] = {0.0, 0.0, -1.0, cut};
    glClipPlane(GL_CLIP_PLANE0, plane);
    glEnable(GL_CLIP_PLANE0);
  } else {
    glDisable(GL_CLIP_PLANE0);
  }

  if (options.show_mesh && impl_->mesh_vertices > 0) {
    if (options.cull_back_faces) {
      glFrontFace(GL_CCW);
      glCullFace(GL_BACK);
      glEnable(GL_CULL_FACE);
    }
    glBindBuffer(GL_ARRAY_BUFFER, impl_->mesh_vbo);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(3, GL_FLOAT, sizeof(Vertex), reinterpret_cast<const void*>(0));
    glColorPointer(4, GL_UNSIGNED_BYTE, sizeof(Vertex), reinterpret_cast<const void*>(offsetof(Vertex, c)));
    glDrawArrays(GL_TRIANGLES, 0, impl_->mesh_vertices);
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glDisable(GL_CULL_FACE);
  }

  if (options.show_voxels && !scene.occupied.empty()) {
    // Colour by height over the voxels below the cut; only the faces turned towards the camera.
    double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
    size_t count = 0;
    for (const Voxel& vx : scene.occupied) {
      if (vx.centre.z() - 0.5 * vx.size_m > cut) continue;
      zmin = std::min(zmin, vx.centre.z());
      zmax = std::max(zmax, vx.centre.z());
      ++count;
    }
    if (count > static_cast<size_t>(options.max_voxels))
      CB_WARN("render: " << count << " occupied voxels, drawing the first " << options.max_voxels);
    const double zspan = std::max(zmax - zmin, 1e-6);
    std::vector<Vertex> quads;
    quads.reserve(std::min<size_t>(count, options.max_voxels) * (view == View::kTop ? 4 : 12));
    size_t drawn = 0;
    const Vec3f eye_f = eye.cast<float>();
    const Vec3f view_dir = -cam.view.block<1, 3>(2, 0).transpose().cast<float>();  // eye's -z
    for (const Voxel& vx : scene.occupied) {
      if (drawn >= static_cast<size_t>(options.max_voxels)) break;
      if (vx.centre.z() - 0.5 * vx.size_m > cut) continue;
      ++drawn;
      const Rgb rgb = Viridis((vx.centre.z() - zmin) / zspan);
      const Vec3f c = vx.centre.cast<float>();
      const float half = static_cast<float>(0.5 * vx.size_m);
      const Vec3f to_eye = view == View::kTop ? Vec3f(-view_dir) : Vec3f(eye_f - c);
      for (const CubeFace& f : kCubeFaces) {
        if (f.n.dot(to_eye) <= 0) continue;
        const float shade = f.n.z() > 0.5f ? 1.0f : (f.n.z() < -0.5f ? 0.55f : (f.n.x() != 0 ? 0.80f : 0.68f));
        for (const Vec3f& k : f.c) quads.push_back(MakeVertex(c + half * k, rgb, shade));
      }
    }
    DrawVertices(GL_QUADS, quads);
  }

  if (options.show_frontiers && !scene.frontiers.empty()) {
    std::vector<Vertex> pts;
    pts.reserve(scene.frontiers.size());
    for (const Vec3& p : scene.frontiers) pts.push_back(MakeVertex(p.cast<float>(), {1.0f, 0.55f, 0.0f}, 1.0f));
    glPointSize(static_cast<float>(options.frontier_size_px));
    DrawVertices(GL_POINTS, pts);
  }

  // Trajectory and markers on top of everything (the cave never hides the path flown).
  glDisable(GL_DEPTH_TEST);
  const size_t n = scene.trajectory.size();
  if (options.show_trajectory && n >= 1) {
    const bool timed = scene.times_s.size() == n;
    const double t0 = timed ? scene.times_s.front() : 0.0;
    const double t1 = std::isfinite(scene.colour_end_s) ? scene.colour_end_s : (timed ? scene.times_s.back() : n - 1.0);
    const double span = std::max(t1 - t0, 1e-9);
    std::vector<Vertex> outline, line;
    outline.reserve(n);
    line.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p = scene.trajectory[i].cast<float>();
      const double t = timed ? scene.times_s[i] : static_cast<double>(i);
      outline.push_back(MakeVertex(p, {0.0f, 0.0f, 0.0f}, 1.0f));
      line.push_back(MakeVertex(p, TimeRamp((t - t0) / span), 1.0f));
    }
    const GLenum mode = n == 1 ? GL_POINTS : GL_LINE_STRIP;
    glLineWidth(static_cast<float>(options.line_width_px + 2.0));
    glPointSize(static_cast<float>(options.line_width_px + 2.0));
    DrawVertices(mode, outline);
    glLineWidth(static_cast<float>(options.line_width_px));
    glPointSize(static_cast<float>(options.line_width_px));
    DrawVertices(mode, line);
  }
  if (options.show_markers && (n >= 1 || scene.has_start)) {
    const Vec3f start = (scene.has_start ? scene.start : scene.trajectory.front()).cast<float>();
    std::vector<Vertex> rim = {MakeVertex(start, {0, 0, 0}, 1.0f)};
    std::vector<Vertex> fill = {MakeVertex(start, {0.10f, 0.80f, 0.20f}, 1.0f)};
    if (n >= 1) {
      const Vec3f cur = scene.trajectory.back().cast<float>();
      rim.push_back(MakeVertex(cur, {0, 0, 0}, 1.0f));
      fill.push_back(MakeVertex(cur, {0.0f, 0.90f, 0.95f}, 1.0f));
    }
    glPointSize(static_cast<float>(options.marker_size_px + 4.0));
    DrawVertices(GL_POINTS, rim);
    glPointSize(static_cast<float>(options.marker_size_px));
    DrawVertices(GL_POINTS, fill);
  }
  glDisable(GL_CLIP_PLANE0);
  glFinish();
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err));

  // OSMesa's buffer has its first row at the bottom; images count rows from the top.
  Image img(w, h);
  const size_t row = static_cast<size_t>(w) * 4;
  for (int y = 0; y < h; ++y)
    std::memcpy(&img.rgba[static_cast<size_t>(y) * row], &impl_->buffer[static_cast<size_t>(h - 1 - y) * row], row);
  return img;
}

Image Renderer::RenderViews(const Scene& scene, const RenderOptions& options) {
  if (options.view == "both")
    return Tile({Render(scene, View::kTop, options), Render(scene, View::kPerspective, options)}, 2);
  return Render(scene, ParseView(options.view), options);
}

void Renderer::Snapshot(const octomap::OcTree* map, const std::vector<Vec3>& trajectory,
                        const std::vector<double>& times_s, const std::vector<Vec3>& frontiers,
                        const RenderOptions& options, const std::string& png_path) {
  Scene scene;
  scene.has_start = has_start_;
  scene.start = start_;
  scene.trajectory = trajectory;
  scene.times_s = times_s;
  scene.frontiers = frontiers;
  if (map) scene.occupied = OccupiedVoxels(*map);
  WritePng(RenderViews(scene, options), png_path);
}

void RenderSnapshot(const world::World& world, const octomap::OcTree* map, const std::vector<Vec3>& trajectory,
                    const std::vector<double>& times_s, const std::vector<Vec3>& frontiers,
                    const RenderOptions& options, const std::string& png_path) {
  Renderer renderer;
  renderer.SetWorld(world);
  renderer.Snapshot(map, trajectory, times_s, frontiers, options, png_path);
}

}  // namespace cb::render
