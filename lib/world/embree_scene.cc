#include "world/embree_scene.h"

#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "core/log.h"

namespace cb::world {

namespace {

// Embree reports errors through this callback; throwing across its C frames is undefined, so the
// callback only logs and the caller checks rtcGetDeviceError after each build step.
void EmbreeErrorCallback(void* /*user*/, RTCError code, const char* message) {
  CB_WARN("Embree error " << static_cast<int>(code) << ": " << (message ? message : ""));
}

void ThrowIfError(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw InputError(
        "", "",
        std::string("Embree failed while ") + what + " (error code " + std::to_string(static_cast<int>(e)) + ")");
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3f ClosestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.f && d2 <= 0.f) return a;
  const Vec3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.f && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.f && d1 >= 0.f && d3 <= 0.f) return a + ab * (d1 / (d1 - d3));
  const Vec3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.f && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.f && d2 >= 0.f && d6 <= 0.f) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.f && (d4 - d3) >= 0.f && (d5 - d6) >= 0.f) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denom = 1.f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct ClosestQueryData {
  const TriangleMesh* mesh;
  Vec3f query;
  float best_d2;
  Vec3f best_point;
};

bool ClosestPointCallback(RTCPointQueryFunctionArguments* args) {
  auto* data = static_cast<ClosestQueryData*>(args->userPtr);
  const Eigen::Vector3i& t = data->mesh->triangles[args->primID];
  const auto& v = data->mesh->vertices;
  const Vec3f q = ClosestPointOnTriangle(data->query, v[t[0]], v[t[1]], v[t[2]]);
  const float d2 = (q - data->query).squaredNorm();
  if (d2 < data->best_d2) {
    data->best_d2 = d2;
    data->best_point = q;
    args->query->radius = std::sqrt(d2);  // shrink the search
    return true;
  }
  return false;
}

}  // namespace

EmbreeScene::EmbreeScene(const TriangleMesh& mesh) : mesh_(mesh) {
  if (mesh_.empty()) throw InputError("", "", "cannot build a ray-casting scene from an empty mesh");
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw InputError("", "", "Embree: rtcNewDevice failed");
  rtcSetDeviceErrorFunction(device_, EmbreeErrorCallback, nullptr);

  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);

  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree reads vertex buffers 16 bytes at a time, so the buffers it allocates are padded; copy
  // into them rather than sharing the std::vector storage.
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh_.vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh_.triangles.size()));
  ThrowIfError(device_, "allocating the mesh buffers");
  for (size_t i = 0; i < mesh_.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = mesh_.vertices[i][k];
  const auto nv = static_cast<int>(mesh_.vertices.size());
  for (size_t i = 0; i < mesh_.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int idx = mesh_.triangles[i][k];
      if (idx < 0 || idx >= nv) {
        rtcReleaseGeometry(geom);
        throw InputError("", "",
                         "mesh triangle " + std::to_string(i) + " references vertex " + std::to_string(idx) + " of " +
                             std::to_string(nv));
      }
      ib[3 * i + k] = static_cast<unsigned>(idx);
    }
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  ThrowIfError(device_, "building the BVH");
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

RayHit EmbreeScene::Intersect(const Vec3f& origin, const Vec3f& dir, float t_near, float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    out.hit = true;
    out.distance_m = rh.ray.tfar;
    out.normal = Vec3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
    out.triangle = rh.hit.primID;
  }
  return out;
}

double EmbreeScene::ClosestDistance(const Vec3& p, double max_radius_m, Vec3* closest) const {
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.radius = static_cast<float>(max_radius_m);
  query.time = 0.f;
  ClosestQueryData data{&mesh_, p.cast<float>(), static_cast<float>(max_radius_m * max_radius_m), Vec3f::Zero()};
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(scene_, &query, &ctx, ClosestPointCallback, &data);
  if (data.best_d2 >= static_cast<float>(max_radius_m * max_radius_m)) return std::numeric_limits<double>::infinity();
  if (closest) *closest = data.best_point.cast<double>();
  return std::sqrt(static_cast<double>(data.best_d2));
}

}  // namespace cb::world
