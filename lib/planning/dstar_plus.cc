#include "planning/dstar_plus.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

namespace cb::planning {
namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kKeyCenter = 32768;  // octomap's tree_max_val at depth 16
constexpr int kKeyMax = 65535;

enum : uint8_t {
  kKnown = 1,
  kOccupied = 2,
  kBorder = 4,
  kDirty = 8,      // in dirty_ (cost changed since the last Plan)
  kMark = 16,      // scratch: in a local work list
  kRisk = 32,      // scratch: d2 needs recomputing
  kProbe = 64,     // scratch: visited by the isolation probe
  kTouched = 128,  // in touched_: g or rhs may be finite
};
constexpr uint8_t kNoRisk = 255;
// aux_ (unseen_surfaces): occupied 26-neighbours in the low bits, the suspect flag in the top one.
constexpr uint8_t kOccupiedNeighbours = 31;
constexpr uint8_t kSuspect = 128;

}  // namespace

const char* ToString(PlanResult::Status s) {
  switch (s) {
    case PlanResult::kFound:
      return "found";
    case PlanResult::kUnreachable:
      return "unreachable";
    case PlanResult::kStartBlocked:
      return "start_blocked";
    case PlanResult::kGoalBlocked:
      return "goal_blocked";
    case PlanResult::kExpansionLimit:
      return "expansion_limit";
  }
  return "?";
}

DStarPlus::DStarPlus(const DStarPlusOptions& options) : opt_(options) {
  if (opt_.risk_voxels < 0 || opt_.risk_voxels > 8)
    throw std::invalid_argument("DStarPlusOptions.risk_voxels must be in [0, 8]");
  // The lowest cost a cell can have scales the (metric, octile) heuristic so it stays admissible.
  h_scale_ = 1.0;
  if (opt_.risk_voxels > 0)
    h_scale_ = std::min(h_scale_, opt_.risk_cost / (3.0 * opt_.risk_voxels * opt_.risk_voxels + 2.0));
  if (opt_.unknown_passable) h_scale_ = std::min(h_scale_, opt_.unknown_cost);
  h_scale_ = std::max(h_scale_, 0.0);
}

// ------------------------------------------------------------------------------------------------
// Window geometry

Vec3i DStarPlus::CoordsOf(uint32_t c) const {
  const int64_t z = c / stride_z_;
  const int64_t rem = c - z * stride_z_;
  const int64_t y = rem / stride_y_;
  return {static_cast<int>(rem - y * stride_y_), static_cast<int>(y), static_cast<int>(z)};
}

uint32_t DStarPlus::IndexOf(const Vec3i& q) const {
  return static_cast<uint32_t>(q.x() + stride_y_ * q.y() + stride_z_ * q.z());
}

Vec3 DStarPlus::CenterOf(uint32_t c) const {
  const Vec3i q = CoordsOf(c) + lo_;
  return ((q.cast<double>().array() - kKeyCenter + 0.5) * res_).matrix();
}

bool DStarPlus::KeyInInterior(const Vec3i& k) const {
  for (int i = 0; i < 3; ++i) {
    const int c = k[i] - lo_[i];
    if (c < border_ || c >= dims_[i] - border_) return false;
  }
  return true;
}

bool DStarPlus::CellOf(const Vec3& p, uint32_t* cell) const {
  if (num_cells_ == 0) return false;
  Vec3i q;
  for (int i = 0; i < 3; ++i) {
    const double k = std::floor(p[i] / res_) + kKeyCenter;
    if (!(k >= 0 && k <= kKeyMax)) return false;
    q[i] = static_cast<int>(k);
  }
  if (!KeyInInterior(q)) return false;
  *cell = IndexOf(q - lo_);
  return true;
}

Aabb DStarPlus::window_m() const {
  if (num_cells_ == 0) return Aabb::Empty();
  Aabb box;
  for (int i = 0; i < 3; ++i) {
    box.min[i] = (lo_[i] + border_ - kKeyCenter) * res_;
    box.max[i] = (lo_[i] + dims_[i] - border_ - kKeyCenter) * res_;
  }
  return box;
}

double DStarPlus::CellCostAt(const Vec3& p) const {
  uint32_t c;
  if (!CellOf(p, &c)) return kInf;
  return cost_[c];
}

bool DStarPlus::NearUnseenSurface(const Vec3& p) const {
  uint32_t c;
  return !near_.empty() && CellOf(p, &c) && near_[c] > 0;
}

// ------------------------------------------------------------------------------------------------
// Cost model

float DStarPlus::ComputeCost(uint32_t c) const {
  const uint8_t s = state_[c];
  if (s & (kBorder | kOccupied)) return kInfF;
  if (body_[c] > 0) return kInfF;
  if (!near_return_.empty() && near_return_[c]) return kInfF;
  // unseen_surfaces: a suspect cell costs what it would if it were unknown (it may hold rock as an
  // unknown voxel may), and every other known cell of its clearance ball at least
  // unseen_surface_cost.
  const bool suspect = !aux_.empty() && (aux_[c] & kSuspect);
  const bool known = (s & kKnown) && !suspect;
  if (!known && !opt_.unknown_passable) return kInfF;
  const bool risky = d2_[c] != kNoRisk;
  const double risk = risky ? opt_.risk_cost / (static_cast<double>(d2_[c]) + 2.0) : 0.0;
  if (known) {
    const double cost = risky ? risk : 1.0;
    if (!near_.empty() && near_[c] > 0) return static_cast<float>(std::max(cost, opt_.unseen_surface_cost));
    return static_cast<float>(cost);
  }
  return static_cast<float>(opt_.unknown_cost + risk);
}

bool DStarPlus::IsSuspect(uint32_t c) const {
  if ((state_[c] & (kKnown | kOccupied | kBorder)) != kKnown) return false;
  const uint32_t below = static_cast<uint32_t>(c - stride_z_), above = static_cast<uint32_t>(c + stride_z_);
  return (!(state_[below] & kKnown) && (aux_[below] & kOccupiedNeighbours) != 0) ||
         (!(state_[above] & kKnown) && (aux_[above] & kOccupiedNeighbours) != 0);
}

void DStarPlus::SetCost(uint32_t c, float cost) {
  if (cost == cost_[c]) return;
  cost_[c] = cost;
  if (searching_ && !(state_[c] & kDirty)) {
    state_[c] |= kDirty;
    dirty_.push_back(c);
  }
}

void DStarPlus::RecomputeRisk(uint32_t c) {
  // Bounds-checked: c may lie near the array edge (within the border).
  const Vec3i q = CoordsOf(c);
  const int r = opt_.risk_voxels;
  int best = kNoRisk;
  for (int dz = -r; dz <= r; ++dz)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const int d2 = dx * dx + dy * dy + dz * dz;
        if (d2 == 0 || d2 >= best) continue;
        const Vec3i n = q + Vec3i(dx, dy, dz);
        if ((n.array() < 0).any() || (n.array() >= dims_.array()).any()) continue;
        if (state_[IndexOf(n)] & kOccupied) best = d2;
      }
  d2_[c] = static_cast<uint8_t>(best);
}

// The cells of the window's interior (border cells are impassable anyway) any point of which is
// closer than the radius to `box`: the same box-to-box gap as the occupied-cell clearance, with the
// return box in place of the voxel's.
void DStarPlus::MarkReturnBox(const ReturnBox& box) {
  if (near_return_.empty()) return;
  const double r = opt_.vehicle_radius_m;
  const Vec3 lo = box.lo.cast<double>(), hi = box.hi.cast<double>();
  // Cell coordinates: key k covers [(k - 32768) res, (k - 32767) res).
  auto cell_lo = [&](double x, int i) { return static_cast<int>(std::floor(x / res_)) + kKeyCenter - lo_[i]; };
  Vec3i a, b;
  for (int i = 0; i < 3; ++i) {
    a[i] = std::max(border_, cell_lo(lo[i] - r, i));
    b[i] = std::min(dims_[i] - 1 - border_, cell_lo(hi[i] + r, i));
  }
  for (int z = a.z(); z <= b.z(); ++z)
    for (int y = a.y(); y <= b.y(); ++y)
      for (int x = a.x(); x <= b.x(); ++x) {
        const Vec3i q(x, y, z);
        double g2 = 0.0;
        for (int i = 0; i < 3; ++i) {
          const double c0 = (q[i] + lo_[i] - kKeyCenter) * res_, c1 = c0 + res_;
          const double gap = std::max({0.0, c0 - hi[i], lo[i] - c1});
          g2 += gap * gap;
        }
        if (g2 >= r * r) continue;
        const uint32_t c = IndexOf(q);
        if (near_return_[c]) continue;
        near_return_[c] = 1;
        SetCost(c, ComputeCost(c));
      }
}

void DStarPlus::AddReturns(const octomap::OcTree& tree, const std::vector<Vec3f>& returns) {
  if (!opt_.return_clearance) return;
  for (const Vec3f& p : returns) {
    octomap::OcTreeKey k;
    if (!tree.coordToKeyChecked(octomap::point3d(p.x(), p.y(), p.z()), k)) continue;
    const uint64_t code = uint64_t(k[0]) | uint64_t(k[1]) << 16 | uint64_t(k[2]) << 32;
    auto [it, inserted] = return_boxes_.try_emplace(code, ReturnBox{p, p});
    ReturnBox& box = it->second;
    if (!inserted) {
      if ((p.array() >= box.lo.array()).all() && (p.array() <= box.hi.array()).all()) continue;
      box.lo = box.lo.cwiseMin(p);
      box.hi = box.hi.cwiseMax(p);
    }
    if (num_cells_ > 0) MarkReturnBox(box);
  }
}

void DStarPlus::UpdateMap(const octomap::OcTree& tree, const std::vector<octomap::OcTreeKey>& changed) {
  if (num_cells_ > 0 && tree.getResolution() != res_)
    throw std::invalid_argument("DStarPlus::UpdateMap: the tree's resolution changed");
  if (num_cells_ == 0) {
    // First call: the window covers every known leaf, the changed keys and the optional box.
    res_ = tree.getResolution();
    Vec3i lo = Vec3i::Constant(kKeyMax), hi = Vec3i::Constant(0);
    bool any = false;
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      const octomap::OcTreeKey k = it.getKey();
      const int size = 1 << (tree.getTreeDepth() - it.getDepth());
      const int half = size / 2;
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], size == 1 ? int(k[i]) : int(k[i]) - half);
        hi[i] = std::max(hi[i], size == 1 ? int(k[i]) : int(k[i]) + half - 1);
      }
      any = true;
    }
    for (const auto& k : changed) {
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], int(k[i]));
        hi[i] = std::max(hi[i], int(k[i]));
      }
      any = true;
    }
    if ((opt_.initial_window_min_m.array() < opt_.initial_window_max_m.array()).all()) {
      const octomap::OcTreeKey a = tree.coordToKey(octomap::point3d(
          opt_.initial_window_min_m.x(), opt_.initial_window_min_m.y(), opt_.initial_window_min_m.z()));
      const octomap::OcTreeKey b = tree.coordToKey(octomap::point3d(
          opt_.initial_window_max_m.x(), opt_.initial_window_max_m.y(), opt_.initial_window_max_m.z()));
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], int(a[i]));
        hi[i] = std::max(hi[i], int(b[i]));
      }
      any = true;
    }
    if (!any) return;
    need_lo_ = lo;
    need_hi_ = hi;
    Rebuild(tree, lo, hi);
    return;
  }
  // Grow when a changed key falls outside the interior. The new window covers the known extent
  // seen so far (need_lo_, need_hi_) plus the margin, not the old window plus the margin: growing
  // from the old window would add the margin on every side at every growth, so the window (and
  // every restart's fill of g and rhs) would swell with the number of growths, not with the map.
  bool grow = false;
  for (const auto& k : changed) {
    const Vec3i q(k[0], k[1], k[2]);
    need_lo_ = need_lo_.cwiseMin(q);
    need_hi_ = need_hi_.cwiseMax(q);
    if (!KeyInInterior(q)) grow = true;
  }
  if (grow) {
    Rebuild(tree, need_lo_, need_hi_);  // re-reads the tree over the whole window
    return;
  }
  ApplyChanges(tree, changed);
}

void DStarPlus::ApplyChanges(const octomap::OcTree& tree, const std::vector<octomap::OcTreeKey>& changed) {
  std::vector<uint32_t> added, removed, touched, state_changed;
  for (const auto& k : changed) {
    const uint32_t c = IndexOf(Vec3i(k[0], k[1], k[2]) - lo_);
    const octomap::OcTreeNode* node = tree.search(k);
    uint8_t s = state_[c] & ~(kKnown | kOccupied);
    if (node) s |= kKnown | (tree.isNodeOccupied(node) ? kOccupied : 0);
    const bool was_occ = state_[c] & kOccupied, is_occ = s & kOccupied;
    if (s == state_[c]) continue;
    state_[c] = s;
    if (opt_.unseen_surfaces) state_changed.push_back(c);
    if (was_occ && !is_occ) removed.push_back(c);
    if (!was_occ && is_occ) added.push_back(c);
    if (!(state_[c] & kMark)) {
      state_[c] |= kMark;
      touched.push_back(c);
    }
  }
  auto touch = [&](uint32_t n) {
    if (!(state_[n] & kMark)) {
      state_[n] |= kMark;
      touched.push_back(n);
    }
  };
  std::vector<uint32_t> recompute;
  for (uint32_t c : removed) {
    for (const Offset& o : offsets_) {
      const uint32_t n = static_cast<uint32_t>(c + o.delta);
      if (o.in_body) --body_[n];
      if (o.in_risk && d2_[n] == o.d2 && !(state_[n] & kRisk)) {
        state_[n] |= kRisk;
        recompute.push_back(n);
      }
      touch(n);
    }
  }
  for (uint32_t c : added) {
    for (const Offset& o : offsets_) {
      const uint32_t n = static_cast<uint32_t>(c + o.delta);
      if (o.in_body) ++body_[n];
      if (o.in_risk && o.d2 < d2_[n]) d2_[n] = static_cast<uint8_t>(o.d2);
      touch(n);
    }
  }
  for (uint32_t n : recompute) {
    state_[n] &= ~kRisk;
    RecomputeRisk(n);
  }
  if (opt_.unseen_surfaces) {
    // Whether a cell is suspect depends on its state, the states of the cells over and under it
    // and their occupied neighbours: re-decide for the cells a change can reach that way.
    for (uint32_t c : removed)
      for (int k = 0; k < 26; ++k) --aux_[c + nbr_[k]];
    for (uint32_t c : added)
      for (int k = 0; k < 26; ++k) ++aux_[c + nbr_[k]];
    std::vector<uint32_t> candidates;
    auto column = [&](uint32_t c) {
      candidates.push_back(c);
      candidates.push_back(static_cast<uint32_t>(c - stride_z_));
      candidates.push_back(static_cast<uint32_t>(c + stride_z_));
    };
    for (uint32_t c : state_changed) column(c);
    for (const std::vector<uint32_t>* list : {&added, &removed})
      for (uint32_t c : *list)
        for (int k = 0; k < 26; ++k) column(static_cast<uint32_t>(c + nbr_[k]));
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (uint32_t c : candidates) {
      const bool was = aux_[c] & kSuspect, now = IsSuspect(c);
      if (was == now) continue;
      aux_[c] = static_cast<uint8_t>(now ? aux_[c] | kSuspect : aux_[c] & ~kSuspect);
      touch(c);
      if (now)
        ++near_[c];
      else
        --near_[c];
      for (const Offset& o : offsets_) {
        if (!o.in_body) continue;
        const uint32_t n = static_cast<uint32_t>(c + o.delta);
        if (now)
          ++near_[n];
        else
          --near_[n];
        touch(n);
      }
    }
  }
  for (uint32_t n : touched) {
    state_[n] &= ~kMark;
    SetCost(n, ComputeCost(n));
  }
}

namespace {

// Clearance (see the header): a cell at voxel offset d from an occupied cell is impassable when
// the gap between the two voxel boxes, res * |max(|d_i| - 1, 0)|, is below the radius (body_vox
// voxels).
bool InBody(double body_vox, int dx, int dy, int dz) {
  auto gap = [](int d) { return std::max(std::abs(d) - 1, 0); };
  const int g2 = gap(dx) * gap(dx) + gap(dy) * gap(dy) + gap(dz) * gap(dz);
  return g2 < body_vox * body_vox;
}

}  // namespace

// The window Rebuild replaces: its geometry and the arrays the search is carried over from.
struct DStarPlus::OldWindow {
  Vec3i lo, dims;
  int64_t sy = 0, sz = 0;
  std::vector<float> cost;
  std::vector<double> g, rhs;
  std::vector<uint8_t> state;
  bool had_search = false;  // a search was under way over a window
};

// The new window (the needed keys plus the margin and the border, inside the key range) with every
// per-cell array reset; the old window's arrays are moved out so the search can be remapped.
DStarPlus::OldWindow DStarPlus::AllocateWindow(const Vec3i& need_lo, const Vec3i& need_hi) {
  const int margin = static_cast<int>(std::ceil(opt_.window_margin_m / res_));
  Vec3i lo, hi;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::max(0, need_lo[i] - margin - border_);
    hi[i] = std::min(kKeyMax, need_hi[i] + margin + border_);
  }
  const Vec3i dims = hi - lo + Vec3i::Ones();
  const size_t n = static_cast<size_t>(dims.x()) * dims.y() * dims.z();
  if (n >= std::numeric_limits<uint32_t>::max())
    throw std::invalid_argument("DStarPlus: planning window too large (" + std::to_string(n) + " cells)");

  OldWindow old;
  old.lo = lo_;
  old.dims = dims_;
  old.sy = stride_y_;
  old.sz = stride_z_;
  old.cost = std::move(cost_);
  old.g = std::move(g_);
  old.rhs = std::move(rhs_);
  old.state = std::move(state_);
  old.had_search = searching_ && !old.cost.empty();

  lo_ = lo;
  dims_ = dims;
  num_cells_ = n;
  stride_y_ = dims.x();
  stride_z_ = static_cast<int64_t>(dims.x()) * dims.y();
  ++reallocations_;
  cost_.assign(n, kInfF);
  g_.assign(n, kInf);
  rhs_.assign(n, kInf);
  heap_pos_.assign(n, -1);
  state_.assign(n, 0);
  d2_.assign(n, kNoRisk);
  body_.assign(n, 0);
  if (opt_.return_clearance)
    near_return_.assign(n, 0);
  else
    near_return_.clear();
  if (opt_.unseen_surfaces) {
    aux_.assign(n, 0);
    near_.assign(n, 0);
  } else {
    aux_.clear();
    near_.clear();
  }
  return old;
}

// The index offsets of the window's strides: the risk cube (half-width r) and clearance ball
// (body_vox) as offsets_, the 26 neighbours with their steps and half step lengths.
void DStarPlus::BuildOffsets(int r, double body_vox, int reach) {
  offsets_.clear();
  for (int dz = -reach; dz <= reach; ++dz)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        const int d2 = dx * dx + dy * dy + dz * dz;
        if (d2 == 0) continue;
        Offset o;
        o.delta = dx + stride_y_ * dy + stride_z_ * dz;
        o.d2 = static_cast<uint8_t>(std::min(d2, 254));
        o.in_risk = std::abs(dx) <= r && std::abs(dy) <= r && std::abs(dz) <= r;
        o.in_body = InBody(body_vox, dx, dy, dz);
        if (o.in_risk || o.in_body) offsets_.push_back(o);
      }
  int k = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        nbr_[k] = dx + stride_y_ * dy + stride_z_ * dz;
        nbr_step_[k] = Vec3i(dx, dy, dz);
        half_len_[k] = 0.5 * res_ * std::sqrt(double(dx * dx + dy * dy + dz * dz));
        ++k;
      }
}

// Cell states: the outer border_ layers as sentinels, and the cells closer than the vehicle radius
// to the outside of the bounds (options.bounds) marked as the border is, then known and occupied
// from the tree's leaves over the window (a coarse leaf sets every cell it covers).
void DStarPlus::ReadCellStates(const octomap::OcTree& tree) {
  const Vec3i& dims = dims_;
  const Vec3i lo = lo_, hi = lo_ + dims_ - Vec3i::Ones();
  // The window coordinates of the cells whose boxes lie at least the vehicle radius inside the
  // bounds, per axis (the gap of 1e-9 voxels forgives rounding where a face meets a cell's).
  Vec3i in_lo = Vec3i::Zero(), in_hi = dims - Vec3i::Ones();
  const Aabb& b = opt_.bounds;
  if ((b.min.array() < b.max.array()).all())
    for (int a = 0; a < 3; ++a) {
      // Window cell x spans [(lo_ + x - kKeyCenter) * res_, (lo_ + x - kKeyCenter + 1) * res_].
      const double rad = opt_.vehicle_radius_m;
      const double first = std::ceil((b.min[a] + rad) / res_ - 1e-9) + kKeyCenter - lo_[a];
      const double last = std::floor((b.max[a] - rad) / res_ + 1e-9) - 1 + kKeyCenter - lo_[a];
      in_lo[a] = static_cast<int>(std::clamp(first, -1.0, static_cast<double>(dims[a])));
      in_hi[a] = static_cast<int>(std::clamp(last, -1.0, static_cast<double>(dims[a])));
    }
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        if (x < border_ || y < border_ || z < border_ || x >= dims.x() - border_ || y >= dims.y() - border_ ||
            z >= dims.z() - border_ || x < in_lo.x() || y < in_lo.y() || z < in_lo.z() || x > in_hi.x() ||
            y > in_hi.y() || z > in_hi.z())
          state_[IndexOf({x, y, z})] |= kBorder;
      }

  const octomap::OcTreeKey kmin(lo.x(), lo.y(), lo.z()), kmax(hi.x(), hi.y(), hi.z());
  for (auto it = tree.begin_leafs_bbx(kmin, kmax), end = tree.end_leafs_bbx(); it != end; ++it) {
    const octomap::OcTreeKey key = it.getKey();
    const int size = 1 << (tree.getTreeDepth() - it.getDepth());
    const int half = size / 2;
    Vec3i a, b;
    for (int i = 0; i < 3; ++i) {
      a[i] = std::max(lo[i], size == 1 ? int(key[i]) : int(key[i]) - half) - lo[i];
      b[i] = std::min(hi[i], size == 1 ? int(key[i]) : int(key[i]) + half - 1) - lo[i];
    }
    const uint8_t s = kKnown | (tree.isNodeOccupied(*it) ? kOccupied : 0);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) state_[IndexOf({x, y, z})] |= s;
  }
}

// unseen_surfaces: occupied neighbour counts in aux_, then the suspect cells (not in the first or
// last layer, which IsSuspect cannot look past).
void DStarPlus::MarkSuspectCells() {
  const Vec3i& dims = dims_;
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        if (!(state_[IndexOf({x, y, z})] & kOccupied)) continue;
        for (int j = 0; j < 26; ++j) {
          const Vec3i q = Vec3i(x, y, z) + nbr_step_[j];
          if ((q.array() < 0).any() || (q.array() >= dims.array()).any()) continue;
          ++aux_[IndexOf(q)];
        }
      }
  for (int z = 1; z + 1 < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        const uint32_t c = IndexOf({x, y, z});
        if (IsSuspect(c)) aux_[c] |= kSuspect;
      }
}

// Risk (d2_) and clearance (body_) from every occupied cell, near_ from every suspect one. Cells
// at least `reach` from the array's faces use offsets_; the others are bounds-checked per offset.
void DStarPlus::SpreadRiskAndClearance(int r, double body_vox, int reach) {
  const Vec3i& dims = dims_;
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        const uint32_t c = IndexOf({x, y, z});
        const bool occupied = state_[c] & kOccupied;
        if (!occupied && (aux_.empty() || !(aux_[c] & kSuspect))) continue;
        const bool inner = x >= reach && y >= reach && z >= reach && x < dims.x() - reach && y < dims.y() - reach &&
                           z < dims.z() - reach;
        if (!occupied) {  // suspect: itself and its clearance ball, inside the array (no border cell)
          ++near_[c];
          for (const Offset& o : offsets_)
            if (o.in_body) ++near_[static_cast<uint32_t>(c + o.delta)];
          continue;
        }
        if (inner) {
          for (const Offset& o : offsets_) {
            const uint32_t m = static_cast<uint32_t>(c + o.delta);
            if (o.in_body) ++body_[m];
            if (o.in_risk && o.d2 < d2_[m]) d2_[m] = o.d2;
          }
          continue;
        }
        for (int dz = -reach; dz <= reach; ++dz)
          for (int dy = -reach; dy <= reach; ++dy)
            for (int dx = -reach; dx <= reach; ++dx) {
              const int d2 = dx * dx + dy * dy + dz * dz;
              if (d2 == 0) continue;
              const Vec3i q(x + dx, y + dy, z + dz);
              if ((q.array() < 0).any() || (q.array() >= dims.array()).any()) continue;
              const uint32_t m = IndexOf(q);
              if (InBody(body_vox, dx, dy, dz)) ++body_[m];
              if (std::abs(dx) <= r && std::abs(dy) <= r && std::abs(dz) <= r && d2 < d2_[m])
                d2_[m] = static_cast<uint8_t>(d2);
            }
      }
}

// Carries the search over: g, rhs and the open list remapped; cells whose cost differs from the
// old window's (new cells: +inf before) become dirty, so the next Plan repairs around them.
void DStarPlus::CarrySearchOver(const OldWindow& old) {
  const Vec3i old_lo = old.lo, old_dims = old.dims;
  const int64_t old_sy = old.sy, old_sz = old.sz;
  const size_t n = num_cells_;
  auto remap = [&](uint32_t old_c) -> uint32_t {
    const int64_t z = old_c / old_sz, y = (old_c - z * old_sz) / old_sy, x = old_c - z * old_sz - y * old_sy;
    const Vec3i q = Vec3i(int(x), int(y), int(z)) + old_lo - lo_;
    return IndexOf(q);
  };
  for (int z = 0; z < old_dims.z(); ++z)
    for (int y = 0; y < old_dims.y(); ++y)
      for (int x = 0; x < old_dims.x(); ++x) {
        const uint32_t oc = static_cast<uint32_t>(x + old_sy * y + old_sz * z);
        const uint32_t c = IndexOf(Vec3i(x, y, z) + old_lo - lo_);
        g_[c] = old.g[oc];
        rhs_[c] = old.rhs[oc];
        if (old.cost[oc] != cost_[c] || (old.state[oc] & kDirty)) state_[c] |= kDirty;
      }
  dirty_.clear();
  for (uint32_t c = 0; c < n; ++c) {
    if (rhs_[c] != kInf || g_[c] != kInf) Touch(c);
    const bool changed_here = (state_[c] & kDirty) != 0;
    const Vec3i q = CoordsOf(c) + lo_ - old_lo;
    const bool was_inside = (q.array() >= 0).all() && (q.array() < old_dims.array()).all();
    if (changed_here || (!was_inside && cost_[c] != kInfF)) {
      state_[c] |= kDirty;
      dirty_.push_back(c);
    }
  }
  for (HeapEntry& e : heap_) e.cell = remap(e.cell);
  std::sort(heap_.begin(), heap_.end(), Less);  // a sorted array is a valid binary heap
  for (size_t i = 0; i < heap_.size(); ++i) heap_pos_[heap_[i].cell] = static_cast<int32_t>(i);
  goal_ = remap(goal_);
  last_start_ = remap(last_start_);
}

// Re-reads the tree over a new window that covers [need_lo, need_hi] (keys): the neighbourhood
// tables, the cell states, risk and clearance and every cost, then the search carried over.
void DStarPlus::Rebuild(const octomap::OcTree& tree, const Vec3i& need_lo, const Vec3i& need_hi) {
  // Neighbourhood: risk cube and clearance ball (centre distance < radius + res/2).
  const int r = opt_.risk_voxels;
  const double body_vox = opt_.vehicle_radius_m / res_;
  const int rb = static_cast<int>(std::ceil(body_vox));
  const int reach = std::max(r, rb);
  // unseen_surfaces: a changed cell decides whether cells up to two layers away are suspect, and
  // a suspect cell marks its clearance ball: two more layers of border keep those in the window.
  border_ = reach + 1 + (opt_.unseen_surfaces ? 2 : 0);

  const OldWindow old = AllocateWindow(need_lo, need_hi);
  BuildOffsets(r, body_vox, reach);
  ReadCellStates(tree);
  if (opt_.unseen_surfaces) MarkSuspectCells();
  SpreadRiskAndClearance(r, body_vox, reach);
  for (const auto& [code, box] : return_boxes_) MarkReturnBox(box);
  for (uint32_t c = 0; c < num_cells_; ++c) cost_[c] = ComputeCost(c);

  touched_.clear();  // state_ was cleared with the arrays: no kTouched flags
  if (!old.had_search) {
    heap_.clear();
    dirty_.clear();
    searching_ = false;
    return;
  }
  CarrySearchOver(old);
}

// ------------------------------------------------------------------------------------------------
// Indexed binary heap

void DStarPlus::HeapSiftUp(size_t i) {
  const HeapEntry e = heap_[i];
  while (i > 0) {
    const size_t p = (i - 1) / 2;
    if (!Less(e, heap_[p])) break;
    HeapSet(i, heap_[p]);
    i = p;
  }
  HeapSet(i, e);
}

void DStarPlus::HeapSiftDown(size_t i) {
  const HeapEntry e = heap_[i];
  const size_t n = heap_.size();
  for (;;) {
    size_t c = 2 * i + 1;
    if (c >= n) break;
    if (c + 1 < n && Less(heap_[c + 1], heap_[c])) ++c;
    if (!Less(heap_[c], e)) break;
    HeapSet(i, heap_[c]);
    i = c;
  }
  HeapSet(i, e);
}

void DStarPlus::HeapPush(uint32_t cell, double k1, double k2) {
  heap_.push_back({k1, k2, cell});
  heap_pos_[cell] = static_cast<int32_t>(heap_.size() - 1);
  HeapSiftUp(heap_.size() - 1);
}

void DStarPlus::HeapUpdate(uint32_t cell, double k1, double k2) {
  const size_t i = static_cast<size_t>(heap_pos_[cell]);
  const HeapEntry old = heap_[i];
  heap_[i].k1 = k1;
  heap_[i].k2 = k2;
  if (Less(heap_[i], old))
    HeapSiftUp(i);
  else
    HeapSiftDown(i);
}

void DStarPlus::HeapRemove(uint32_t cell) {
  const size_t i = static_cast<size_t>(heap_pos_[cell]);
  heap_pos_[cell] = -1;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  if (i == heap_.size()) return;
  const HeapEntry old = heap_[i];
  HeapSet(i, last);
  if (Less(last, old))
    HeapSiftUp(i);
  else
    HeapSiftDown(i);
}

// ------------------------------------------------------------------------------------------------
// D* Lite (optimised, Koenig & Likhachev 2002 Fig. 4). The search runs from the goal; g(s) is the
// cost from s to the goal; the start moves, km accumulates the heuristic drift.

double DStarPlus::Heuristic(uint32_t a, uint32_t b) const {
  const Vec3i d = (CoordsOf(a) - CoordsOf(b)).cwiseAbs();
  int v[3] = {d.x(), d.y(), d.z()};
  std::sort(v, v + 3);  // v[2] >= v[1] >= v[0]
  constexpr double kS2 = 1.4142135623730951, kS3 = 1.7320508075688772;
  const double octile = kS3 * v[0] + kS2 * (v[1] - v[0]) + (v[2] - v[1]);
  // Slightly shrunk so rounding of the edge costs can never make it inadmissible (g and rhs are
  // doubles, whose rounding is far below this slack; see the header).
  return octile * res_ * h_scale_ * (1.0 - 1e-6);
}

void DStarPlus::Key(uint32_t u, double* k1, double* k2) const {
  const double m = std::min(g_[u], rhs_[u]);
  *k1 = m + Heuristic(last_start_, u) + km_;
  *k2 = m;
}

void DStarPlus::UpdateVertex(uint32_t u) {
  const bool in_heap = heap_pos_[u] >= 0;
  if (g_[u] != rhs_[u]) {
    double k1, k2;
    Key(u, &k1, &k2);
    if (in_heap)
      HeapUpdate(u, k1, k2);
    else
      HeapPush(u, k1, k2);
  } else if (in_heap) {
    HeapRemove(u);
  }
}

double DStarPlus::MinSuccessor(uint32_t u) const {
  double best = kInf;
  if (cost_[u] == kInfF) return best;
  for (int k = 0; k < 26; ++k) {
    const double c = EdgeCost(u, k);
    const double v = c + g_[u + nbr_[k]];
    if (v < best) best = v;
  }
  return best;
}

size_t DStarPlus::IsolatedComponentSize(uint32_t start, uint32_t goal, size_t cap) {
  // Breadth-first over passable cells (the border layers are impassable, so no bounds checks).
  probe_.clear();
  probe_.push_back(start);
  state_[start] |= kProbe;
  bool met = start == goal;
  size_t head = 0;
  while (!met && head < probe_.size() && probe_.size() <= cap) {
    const uint32_t u = probe_[head++];
    for (int k = 0; k < 26; ++k) {
      const uint32_t v = static_cast<uint32_t>(u + nbr_[k]);
      if ((state_[v] & kProbe) || cost_[v] == kInfF) continue;
      if (v == goal) {
        met = true;
        break;
      }
      state_[v] |= kProbe;
      probe_.push_back(v);
    }
  }
  const bool isolated = !met && head == probe_.size();
  for (uint32_t c : probe_) state_[c] &= ~kProbe;
  return isolated ? probe_.size() : 0;
}

void DStarPlus::Touch(uint32_t c) {
  if (state_[c] & kTouched) return;
  state_[c] |= kTouched;
  touched_.push_back(c);
}

void DStarPlus::ClearSearchValues() {
  // Every cell with a finite g or rhs is in touched_ (rhs is made finite only through Touch, and g
  // only by copying a finite rhs), so resetting those restores the all-infinite state.
  if (opt_.lazy_reset) {
    for (uint32_t c : touched_) g_[c] = rhs_[c] = kInf;
  } else {
    std::fill(g_.begin(), g_.end(), kInf);
    std::fill(rhs_.begin(), rhs_.end(), kInf);
  }
  for (uint32_t c : touched_) state_[c] &= ~kTouched;
  touched_.clear();
}

void DStarPlus::InitSearch(uint32_t start, uint32_t goal) {
  ClearSearchValues();
  for (const HeapEntry& e : heap_) heap_pos_[e.cell] = -1;
  heap_.clear();
  for (uint32_t c : dirty_) state_[c] &= ~kDirty;
  dirty_.clear();
  km_ = 0.0;
  last_start_ = start;
  goal_ = goal;
  searching_ = true;
  rhs_[goal] = 0.0;
  Touch(goal);
  HeapPush(goal, Heuristic(start, goal), 0.0);
}

void DStarPlus::ResetSearch() {
  if (!searching_) return;
  for (const HeapEntry& e : heap_) heap_pos_[e.cell] = -1;
  heap_.clear();
  for (uint32_t c : dirty_) state_[c] &= ~kDirty;
  dirty_.clear();
  searching_ = false;
}

void DStarPlus::ProcessDirty() {
  std::vector<uint32_t> work;
  work.reserve(dirty_.size() * 4);
  auto add = [&](uint32_t u) {
    if (state_[u] & (kMark | kBorder)) return;
    state_[u] |= kMark;
    work.push_back(u);
  };
  for (uint32_t c : dirty_) {
    state_[c] &= ~kDirty;
    if (cost_[c] == kInfF) {
      // Impassable now: every edge at c is +inf, so its own g is never used again.
      g_[c] = rhs_[c] = kInf;
      if (heap_pos_[c] >= 0) HeapRemove(c);
    } else {
      add(c);
    }
    if (state_[c] & kBorder) continue;
    for (int k = 0; k < 26; ++k) {
      const uint32_t n = static_cast<uint32_t>(c + nbr_[k]);
      if (cost_[n] != kInfF) add(n);
    }
  }
  dirty_.clear();
  for (uint32_t u : work) {
    state_[u] &= ~kMark;
    if (u != goal_) {
      rhs_[u] = MinSuccessor(u);
      if (rhs_[u] != kInf) Touch(u);
    }
    UpdateVertex(u);
  }
}

bool DStarPlus::ChangeNearGoal(uint32_t start) const {
  if (opt_.restart_g_fraction <= 0.0 || dirty_.empty()) return false;
  const double gs = std::min(g_[start], rhs_[start]);
  if (!std::isfinite(gs)) return false;  // the old search never reached the start: repair
  const double threshold = opt_.restart_g_fraction * gs;
  for (uint32_t c : dirty_)
    if (std::min(g_[c], rhs_[c]) < threshold) return true;
  return false;
}

size_t DStarPlus::ComputeShortestPath(size_t max_expansions, bool* capped) {
  const uint32_t s = last_start_;
  size_t expansions = 0;
  *capped = false;
  while (!heap_.empty()) {
    const HeapEntry top = heap_[0];
    double ks1, ks2;
    Key(s, &ks1, &ks2);
    const bool top_lower = top.k1 < ks1 || (top.k1 == ks1 && top.k2 < ks2);
    if (!top_lower && !(rhs_[s] > g_[s])) break;
    const uint32_t u = top.cell;
    double kn1, kn2;
    Key(u, &kn1, &kn2);
    if (top.k1 < kn1 || (top.k1 == kn1 && top.k2 < kn2)) {
      HeapUpdate(u, kn1, kn2);
      continue;
    }
    if (expansions >= max_expansions) {
      *capped = true;
      break;
    }
    ++expansions;
    if (g_[u] > rhs_[u]) {
      g_[u] = rhs_[u];
      HeapRemove(u);
      const double gu = g_[u];
      for (int k = 0; k < 26; ++k) {
        const uint32_t p = static_cast<uint32_t>(u + nbr_[k]);
        if (cost_[p] == kInfF || p == goal_) continue;
        const double c = EdgeCost(u, k);  // symmetric: c(p, u) == c(u, p)
        const double v = c + gu;
        if (v < rhs_[p]) {
          if (rhs_[p] == kInf) Touch(p);
          rhs_[p] = v;
          UpdateVertex(p);
        }
      }
    } else {
      const double g_old = g_[u];
      g_[u] = kInf;
      for (int k = 0; k < 26; ++k) {
        const uint32_t p = static_cast<uint32_t>(u + nbr_[k]);
        if (cost_[p] == kInfF || p == goal_) continue;
        const double c = EdgeCost(u, k);
        const double v = c + g_old;
        if (rhs_[p] == v) {
          rhs_[p] = MinSuccessor(p);
          UpdateVertex(p);
        }
      }
      UpdateVertex(u);  // rhs(u) does not depend on g(u)
    }
  }
  return expansions;
}

bool DStarPlus::ExtractPath(std::vector<uint32_t>* cells) const {
  cells->clear();
  uint32_t cur = last_start_;
  cells->push_back(cur);
  const size_t max_steps = num_cells_;
  while (cur != goal_) {
    double best = kInf;
    uint32_t next = cur;
    for (int k = 0; k < 26; ++k) {
      const uint32_t n = static_cast<uint32_t>(cur + nbr_[k]);
      const double c = EdgeCost(cur, k);
      const double v = c + g_[n];
      if (v < best) {
        best = v;
        next = n;
      }
    }
    if (best == kInf || cells->size() > max_steps) return false;
    cur = next;
    cells->push_back(cur);
  }
  return true;
}

// ------------------------------------------------------------------------------------------------
// Post-processing

double DStarPlus::SegmentCost(const Vec3& a, const Vec3& b) const {
  if (num_cells_ == 0) return kInf;
  // Continuous cell coordinates in the window: cell c covers [c, c + 1).
  Vec3 pa, pb;
  for (int i = 0; i < 3; ++i) {
    pa[i] = a[i] / res_ + kKeyCenter - lo_[i];
    pb[i] = b[i] / res_ + kKeyCenter - lo_[i];
  }
  const double length = (b - a).norm();
  Vec3i cell;
  for (int i = 0; i < 3; ++i) cell[i] = static_cast<int>(std::floor(pa[i]));
  auto cost_at = [&](const Vec3i& q) -> double {
    if ((q.array() < 0).any() || (q.array() >= dims_.array()).any()) return kInf;
    return cost_[IndexOf(q)];
  };
  if (length == 0.0) return cost_at(cell) == kInf ? kInf : 0.0;
  const Vec3 d = pb - pa;
  Vec3i step;
  Vec3 t_max, t_delta;
  for (int i = 0; i < 3; ++i) {
    if (d[i] > 0) {
      step[i] = 1;
      t_max[i] = (cell[i] + 1 - pa[i]) / d[i];
      t_delta[i] = 1.0 / d[i];
    } else if (d[i] < 0) {
      step[i] = -1;
      t_max[i] = (cell[i] - pa[i]) / d[i];
      t_delta[i] = -1.0 / d[i];
    } else {
      step[i] = 0;
      t_max[i] = kInf;
      t_delta[i] = kInf;
    }
  }
  double t = 0.0, total = 0.0;
  constexpr double kEpsM = 1e-9;  // slivers through cell corners and edges count as zero length
  for (int guard = 0; guard < 1 << 24; ++guard) {
    int axis = 0;
    if (t_max[1] < t_max[axis]) axis = 1;
    if (t_max[2] < t_max[axis]) axis = 2;
    const double t_next = std::min(1.0, t_max[axis]);
    const double len = (t_next - t) * length;
    if (len > kEpsM) {
      const double c = cost_at(cell);
      if (c == kInf) return kInf;
      total += len * c;
    }
    if (t_next >= 1.0) break;
    t = t_next;
    cell[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
  return total;
}

double DStarPlus::PolylineCost(const std::vector<Vec3>& points) const {
  double total = 0.0;
  for (size_t i = 1; i < points.size(); ++i) total += SegmentCost(points[i - 1], points[i]);
  return total;
}

void DStarPlus::Postprocess(const std::vector<uint32_t>& cells, PlanResult* r) const {
  const size_t n = cells.size();
  std::vector<Vec3> pts(n);
  std::vector<double> prefix(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    pts[i] = CenterOf(cells[i]);
    if (i > 0) {
      const Vec3i step = CoordsOf(cells[i]) - CoordsOf(cells[i - 1]);
      const double len = res_ * step.cast<double>().norm();
      prefix[i] = prefix[i - 1] + 0.5 * len * (double(cost_[cells[i - 1]]) + double(cost_[cells[i]]));
    }
  }
  r->grid_path = pts;
  r->grid_cost = prefix[n - 1];
  if (!opt_.shortcut || n <= 2) {
    r->path = pts;
    r->cost = r->grid_cost;
  } else {
    // Greedy: from each anchor, extend the straight segment while its cost stays at or below the
    // cost of the grid sub-path it replaces (1e-9 relative slack for rounding of collinear runs).
    r->path.clear();
    r->path.push_back(pts[0]);
    double cost = 0.0;
    size_t i = 0;
    while (i + 1 < n) {
      size_t j = i + 1;
      double seg = prefix[j] - prefix[i];
      while (j + 1 < n) {
        const double sub = prefix[j + 1] - prefix[i];
        const double sc = SegmentCost(pts[i], pts[j + 1]);
        if (!(sc <= sub * (1.0 + 1e-9))) break;
        ++j;
        seg = std::min(sc, sub);
      }
      r->path.push_back(pts[j]);
      cost += seg;
      i = j;
    }
    r->cost = cost;
  }
  // Waypoints: every corner, and intermediate points no more than waypoint_spacing_m apart.
  r->waypoints.clear();
  r->waypoints.push_back(r->path.front());
  for (size_t k = 1; k < r->path.size(); ++k) {
    const Vec3 a = r->path[k - 1], b = r->path[k];
    const double len = (b - a).norm();
    const int m = std::max(1, static_cast<int>(std::ceil(len / opt_.waypoint_spacing_m - 1e-9)));
    for (int s = 1; s <= m; ++s) r->waypoints.push_back(a + (b - a) * (double(s) / m));
  }
}

// ------------------------------------------------------------------------------------------------
// Plan

PlanResult DStarPlus::Plan(const Vec3& start, const Vec3& goal) {
  PlanResult r;
  if (!has_home_) SetHome(start);
  if (num_cells_ == 0) {
    r.status = PlanResult::kUnreachable;
    r.message = "no map yet (UpdateMap was never given a known voxel)";
    return r;
  }
  uint32_t s, g;
  if (!CellOf(start, &s)) {
    r.status = PlanResult::kStartBlocked;
    r.message = "start lies outside the planning window";
    return r;
  }
  if (!CellOf(goal, &g)) {
    r.status = PlanResult::kUnreachable;
    r.message = "goal lies outside the planning window (beyond the known map and its margin)";
    return r;
  }
  if (cost_[s] == kInfF) {
    r.status = PlanResult::kStartBlocked;
    r.message = (state_[s] & kOccupied) ? "start cell is occupied"
                : (state_[s] & kKnown)  ? "start cell is within the vehicle radius of an occupied cell"
                                        : "start cell is unknown and unknown_passable is false";
    return r;
  }
  if (cost_[g] == kInfF) {
    r.status = PlanResult::kGoalBlocked;
    r.message = (state_[g] & kOccupied) ? "goal cell is occupied"
                : (state_[g] & kKnown)  ? "goal cell is within the vehicle radius of an occupied cell"
                                        : "goal cell is unknown and unknown_passable is false";
    return r;
  }
  if (opt_.isolation_probe_cells > 0) {
    const size_t n = IsolatedComponentSize(s, g, static_cast<size_t>(opt_.isolation_probe_cells));
    if (n > 0) {
      r.status = PlanResult::kUnreachable;
      r.start_isolated = true;
      r.start_component_cells = n;
      r.message = "goal not reachable from start: the start's component has only " + std::to_string(n) +
                  " passable cells and the goal is not among them";
      return r;
    }
  }
  if (searching_ && g == goal_ && ChangeNearGoal(s)) {
    InitSearch(s, g);
    r.policy_restart = true;
  } else if (searching_ && g == goal_) {
    km_ += Heuristic(last_start_, s);
    last_start_ = s;
    ProcessDirty();
    r.repaired = true;
  } else {
    InitSearch(s, g);
  }
  bool capped = false;
  r.expansions = ComputeShortestPath(static_cast<size_t>(opt_.max_expansions), &capped);
  if (capped) {
    r.status = PlanResult::kExpansionLimit;
    r.message = "expansion limit (" + std::to_string(opt_.max_expansions) +
                ") reached; the search is kept and continues on the next Plan";
    return r;
  }
  // Optimised D* Lite may stop with the start locally overconsistent: its cost is rhs(start).
  if (rhs_[s] == kInf) {
    r.status = PlanResult::kUnreachable;
    r.message = "goal not reachable from start: the search from the goal exhausted its component after " +
                std::to_string(r.expansions) + " expansions";
    return r;
  }
  std::vector<uint32_t> cells;
  if (!ExtractPath(&cells)) {
    r.status = PlanResult::kUnreachable;
    r.message = "internal: path extraction failed";
    return r;
  }
  r.status = PlanResult::kFound;
  Postprocess(cells, &r);
  return r;
}

void DStarPlus::SetHome(const Vec3& home) {
  home_ = home;
  has_home_ = true;
}

PlanResult DStarPlus::PlanHome(const Vec3& from) {
  if (!has_home_) {
    PlanResult r;
    r.status = PlanResult::kUnreachable;
    r.message = "no home position (SetHome or a first Plan)";
    return r;
  }
  return Plan(from, home_);
}

}  // namespace cb::planning
