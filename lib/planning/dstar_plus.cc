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
  default_inside_ = Cell{kInf, kInf, 0.0f, -1, 0, 0, 0, kNoRisk, 0, 0};
  default_inside_.cost = ComputeCost(default_inside_);
  default_border_ = default_inside_;
  default_border_.state = kBorder;
  default_border_.cost = kInfF;
}

// ------------------------------------------------------------------------------------------------
// Bricks and window geometry

int32_t DStarPlus::AllocateBrick(CellId c) {
  const Vec3i k = KeyOf(c);
  const Vec3i b(k.x() >> kBrickBits, k.y() >> kBrickBits, k.z() >> kBrickBits);
  const Vec3i t = b - table_lo_;
  if ((t.array() < 0).any() || (t.array() >= table_dims_.array()).any())
    throw std::logic_error("DStarPlus: a cell outside the planning window was written");
  const int32_t index = static_cast<int32_t>(bricks_.size());
  std::unique_ptr<Cell[]> cells(new Cell[kBrickCells]);
  const Vec3i base = b * kBrickEdge;
  for (int z = 0; z < kBrickEdge; ++z)
    for (int y = 0; y < kBrickEdge; ++y)
      for (int x = 0; x < kBrickEdge; ++x) {
        const CellId id = IdOf(base + Vec3i(x, y, z));
        cells[LocalOf(id)] = InPassableBox(id) ? default_inside_ : default_border_;
      }
  bricks_.push_back(std::move(cells));
  brick_coords_.push_back(b);
  brick_table_[size_t(t.x()) + size_t(table_dims_.x()) * (size_t(t.y()) + size_t(table_dims_.y()) * size_t(t.z()))] =
      index;
  return index;
}

void DStarPlus::LayOutBrickTable() {
  Vec3i lo, hi;
  for (int i = 0; i < 3; ++i) {
    lo[i] = lo_[i] >> kBrickBits;
    hi[i] = (lo_[i] + dims_[i] - 1) >> kBrickBits;
  }
  table_lo_ = lo;
  table_dims_ = hi - lo + Vec3i::Ones();
  brick_table_.assign(size_t(table_dims_.x()) * size_t(table_dims_.y()) * size_t(table_dims_.z()), -1);
  for (size_t i = 0; i < bricks_.size(); ++i) {
    const Vec3i t = brick_coords_[i] - table_lo_;
    brick_table_[size_t(t.x()) + size_t(table_dims_.x()) * (size_t(t.y()) + size_t(table_dims_.y()) * size_t(t.z()))] =
        static_cast<int32_t>(i);
  }
}

void DStarPlus::SetPassableBox() {
  for (int a = 0; a < 3; ++a) {
    in_lo_[a] = lo_[a] + border_;
    in_hi_[a] = lo_[a] + dims_[a] - 1 - border_;
  }
  // The cells whose boxes lie at least the vehicle radius inside the bounds (the gap of 1e-9
  // voxels forgives rounding where a face meets a cell's). Key k spans [(k - kKeyCenter) res,
  // (k - kKeyCenter + 1) res].
  const Aabb& b = opt_.bounds;
  if ((b.min.array() < b.max.array()).all())
    for (int a = 0; a < 3; ++a) {
      const double rad = opt_.vehicle_radius_m;
      const double first = std::ceil((b.min[a] + rad) / res_ - 1e-9) + kKeyCenter;
      const double last = std::floor((b.max[a] - rad) / res_ + 1e-9) - 1 + kKeyCenter;
      in_lo_[a] = std::max(in_lo_[a], static_cast<int>(std::clamp(first, -1.0, double(kKeyMax) + 1)));
      in_hi_[a] = std::min(in_hi_[a], static_cast<int>(std::clamp(last, -1.0, double(kKeyMax) + 1)));
    }
}

Vec3 DStarPlus::CenterOf(CellId c) const {
  const Vec3i q = KeyOf(c);
  return ((q.cast<double>().array() - kKeyCenter + 0.5) * res_).matrix();
}

bool DStarPlus::KeyInInterior(const Vec3i& k) const {
  for (int i = 0; i < 3; ++i) {
    const int c = k[i] - lo_[i];
    if (c < border_ || c >= dims_[i] - border_) return false;
  }
  return true;
}

bool DStarPlus::CellOf(const Vec3& p, CellId* cell) const {
  if (num_cells_ == 0) return false;
  Vec3i q;
  for (int i = 0; i < 3; ++i) {
    const double k = std::floor(p[i] / res_) + kKeyCenter;
    if (!(k >= 0 && k <= kKeyMax)) return false;
    q[i] = static_cast<int>(k);
  }
  if (!KeyInInterior(q)) return false;
  *cell = IdOf(q);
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
  CellId c;
  if (!CellOf(p, &c)) return kInf;
  return At(c).cost;
}

bool DStarPlus::NearUnseenSurface(const Vec3& p) const {
  CellId c;
  return opt_.unseen_surfaces && CellOf(p, &c) && At(c).near > 0;
}

// ------------------------------------------------------------------------------------------------
// Cost model

float DStarPlus::ComputeCost(const Cell& cell) const {
  const uint8_t s = cell.state;
  if (s & (kBorder | kOccupied)) return kInfF;
  if (cell.body > 0) return kInfF;
  if (opt_.return_clearance && cell.near_return) return kInfF;
  // unseen_surfaces: a suspect cell costs what it would if it were unknown (it may hold rock as an
  // unknown voxel may), and every other known cell of its clearance ball at least
  // unseen_surface_cost.
  const bool suspect = opt_.unseen_surfaces && (cell.aux & kSuspect);
  const bool known = (s & kKnown) && !suspect;
  if (!known && !opt_.unknown_passable) return kInfF;
  const bool risky = cell.d2 != kNoRisk;
  const double risk = risky ? opt_.risk_cost / (static_cast<double>(cell.d2) + 2.0) : 0.0;
  if (known) {
    const double cost = risky ? risk : 1.0;
    if (opt_.unseen_surfaces && cell.near > 0) return static_cast<float>(std::max(cost, opt_.unseen_surface_cost));
    return static_cast<float>(cost);
  }
  return static_cast<float>(opt_.unknown_cost + risk);
}

bool DStarPlus::IsSuspect(CellId c) const {
  if ((At(c).state & (kKnown | kOccupied | kBorder)) != kKnown) return false;
  const Cell& below = At(c - (CellId(1) << (2 * kIdBits)));
  const Cell& above = At(c + (CellId(1) << (2 * kIdBits)));
  return (!(below.state & kKnown) && (below.aux & kOccupiedNeighbours) != 0) ||
         (!(above.state & kKnown) && (above.aux & kOccupiedNeighbours) != 0);
}

void DStarPlus::MarkDirty(CellId c, Cell& cell) {
  if (searching_ && !(cell.state & kDirty)) {
    cell.state |= kDirty;
    dirty_.push_back(c);
  }
}

void DStarPlus::SetCost(CellId c, float cost) {
  if (cost == At(c).cost) return;
  Cell& cell = Mut(c);
  cell.cost = cost;
  MarkDirty(c, cell);
}

void DStarPlus::RecomputeRisk(CellId c) {
  const int r = opt_.risk_voxels;
  int best = kNoRisk;
  for (int dz = -r; dz <= r; ++dz)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const int d2 = dx * dx + dy * dy + dz * dz;
        if (d2 == 0 || d2 >= best) continue;
        if (At(c + static_cast<CellId>(Delta(dx, dy, dz))).state & kOccupied) best = d2;
      }
  Mut(c).d2 = static_cast<uint8_t>(best);
}

// The cells of the window any point of which is closer than the radius to `box`: the same
// box-to-box gap as the occupied-cell clearance, with the return box in place of the voxel's. The
// border layers are marked too (their cost stays +inf), so cells the window takes in as it grows
// carry the mark already.
void DStarPlus::MarkReturnBox(const ReturnBox& box) {
  if (!opt_.return_clearance) return;
  const double r = opt_.vehicle_radius_m;
  const Vec3 lo = box.lo.cast<double>(), hi = box.hi.cast<double>();
  // Key k covers [(k - 32768) res, (k - 32767) res).
  auto key_lo = [&](double x) { return static_cast<int>(std::floor(x / res_)) + kKeyCenter; };
  Vec3i a, b;
  for (int i = 0; i < 3; ++i) {
    a[i] = std::max(lo_[i], key_lo(lo[i] - r));
    b[i] = std::min(lo_[i] + dims_[i] - 1, key_lo(hi[i] + r));
  }
  for (int z = a.z(); z <= b.z(); ++z)
    for (int y = a.y(); y <= b.y(); ++y)
      for (int x = a.x(); x <= b.x(); ++x) {
        const Vec3i q(x, y, z);
        double g2 = 0.0;
        for (int i = 0; i < 3; ++i) {
          const double c0 = (q[i] - kKeyCenter) * res_, c1 = c0 + res_;
          const double gap = std::max({0.0, c0 - hi[i], lo[i] - c1});
          g2 += gap * gap;
        }
        if (g2 >= r * r) continue;
        const CellId c = IdOf(q);
        if (At(c).near_return) continue;
        Mut(c).near_return = 1;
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
    BuildFirst(tree);
    return;
  }
  // Grow when a changed key falls outside the interior. The new window covers the known extent
  // seen so far (need_lo_, need_hi_) plus the margin, not the old window plus the margin: growing
  // from the old window would add the margin on every side at every growth, so the window would
  // swell with the number of growths, not with the map.
  bool grow = false;
  for (const auto& k : changed) {
    const Vec3i q(k[0], k[1], k[2]);
    need_lo_ = need_lo_.cwiseMin(q);
    need_hi_ = need_hi_.cwiseMax(q);
    if (!KeyInInterior(q)) grow = true;
  }
  if (grow) Grow();
  ApplyChanges(tree, changed);
}

void DStarPlus::ApplyChanges(const octomap::OcTree& tree, const std::vector<octomap::OcTreeKey>& changed) {
  std::vector<CellId> added, removed, touched, state_changed;
  auto touch = [&](CellId n) {
    Cell& cell = Mut(n);
    if (!(cell.state & kMark)) {
      cell.state |= kMark;
      touched.push_back(n);
    }
  };
  for (const auto& k : changed) {
    const CellId c = IdOf(Vec3i(k[0], k[1], k[2]));
    const octomap::OcTreeNode* node = tree.search(k);
    const uint8_t old_state = At(c).state;
    uint8_t s = old_state & ~(kKnown | kOccupied);
    if (node) s |= kKnown | (tree.isNodeOccupied(node) ? kOccupied : 0);
    const bool was_occ = old_state & kOccupied, is_occ = s & kOccupied;
    if (s == old_state) continue;
    Mut(c).state = s;
    if (opt_.unseen_surfaces) state_changed.push_back(c);
    if (was_occ && !is_occ) removed.push_back(c);
    if (!was_occ && is_occ) added.push_back(c);
    touch(c);
  }
  std::vector<CellId> recompute;
  auto touch_cell = [&](CellId n, Cell& cell) {
    if (!(cell.state & kMark)) {
      cell.state |= kMark;
      touched.push_back(n);
    }
  };
  for (CellId c : removed) {
    for (const Offset& o : offsets_) {
      const CellId n = c + static_cast<CellId>(o.delta);
      Cell& cell = Mut(n);
      if (o.in_body) --cell.body;
      if (o.in_risk && cell.d2 == o.d2 && !(cell.state & kRisk)) {
        cell.state |= kRisk;
        recompute.push_back(n);
      }
      touch_cell(n, cell);
    }
  }
  for (CellId c : added) {
    for (const Offset& o : offsets_) {
      const CellId n = c + static_cast<CellId>(o.delta);
      Cell& cell = Mut(n);
      if (o.in_body) ++cell.body;
      if (o.in_risk && o.d2 < cell.d2) cell.d2 = static_cast<uint8_t>(o.d2);
      touch_cell(n, cell);
    }
  }
  for (CellId n : recompute) {
    Mut(n).state &= ~kRisk;
    RecomputeRisk(n);
  }
  if (opt_.unseen_surfaces) {
    // Whether a cell is suspect depends on its state, the states of the cells over and under it
    // and their occupied neighbours: re-decide for the cells a change can reach that way.
    for (CellId c : removed)
      for (int k = 0; k < 26; ++k) --Mut(c + static_cast<CellId>(nbr_[k])).aux;
    for (CellId c : added)
      for (int k = 0; k < 26; ++k) ++Mut(c + static_cast<CellId>(nbr_[k])).aux;
    std::vector<CellId> candidates;
    const CellId up = CellId(1) << (2 * kIdBits);
    auto column = [&](CellId c) {
      candidates.push_back(c);
      candidates.push_back(c - up);
      candidates.push_back(c + up);
    };
    for (CellId c : state_changed) column(c);
    for (const std::vector<CellId>* list : {&added, &removed})
      for (CellId c : *list)
        for (int k = 0; k < 26; ++k) column(c + static_cast<CellId>(nbr_[k]));
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (CellId c : candidates) {
      const bool was = At(c).aux & kSuspect, now = IsSuspect(c);
      if (was == now) continue;
      Cell& cell = Mut(c);
      cell.aux = static_cast<uint8_t>(now ? cell.aux | kSuspect : cell.aux & ~kSuspect);
      touch(c);
      if (now)
        ++cell.near;
      else
        --cell.near;
      for (const Offset& o : offsets_) {
        if (!o.in_body) continue;
        const CellId n = c + static_cast<CellId>(o.delta);
        Cell& nc = Mut(n);
        if (now)
          ++nc.near;
        else
          --nc.near;
        touch(n);
      }
    }
  }
  for (CellId n : touched) {
    Cell& cell = Mut(n);
    cell.state &= ~kMark;
    const float cost = ComputeCost(cell);
    if (cost == cell.cost) continue;
    cell.cost = cost;
    MarkDirty(n, cell);
  }
}

namespace {

// Whether voxel offset (dx, dy, dz) lies in the clearance ball (voxel units). clearance_from =
// cell: the closest points of the two unit boxes are closer than body_vox, i.e. some point of the
// cell is within the radius of some point of the occupied voxel. centre: the cell's centre is
// closer than body_vox to some point of the occupied voxel.
bool InBody(double body_vox, int dx, int dy, int dz, bool from_centre) {
  auto gap = [&](int d) { return std::max(0.0, std::abs(d) - (from_centre ? 0.5 : 1.0)); };
  const double g2 = gap(dx) * gap(dx) + gap(dy) * gap(dy) + gap(dz) * gap(dz);
  return g2 < body_vox * body_vox;
}

}  // namespace

// The id offsets of the risk cube (half-width r) and clearance ball (body_vox) as offsets_, the 26
// neighbours with their steps and half step lengths.
void DStarPlus::BuildOffsets(int r, double body_vox, int reach, bool from_centre) {
  offsets_.clear();
  box_ball_.clear();
  box_ball_.push_back(0);  // the cell itself
  from_centre_ = from_centre;
  for (int dz = -reach; dz <= reach; ++dz)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        const int d2 = dx * dx + dy * dy + dz * dz;
        if (d2 == 0) continue;
        Offset o;
        o.delta = Delta(dx, dy, dz);
        o.d2 = static_cast<uint8_t>(std::min(d2, 254));
        o.in_risk = std::abs(dx) <= r && std::abs(dy) <= r && std::abs(dz) <= r;
        o.in_body = InBody(body_vox, dx, dy, dz, from_centre);
        if (o.in_risk || o.in_body) offsets_.push_back(o);
        if (from_centre && InBody(body_vox, dx, dy, dz, false)) box_ball_.push_back(o.delta);
      }
  int k = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        nbr_[k] = Delta(dx, dy, dz);
        nbr_local_[k] = dx + dy * kBrickEdge + dz * kBrickEdge * kBrickEdge;
        const int d[3] = {dx, dy, dz};
        nbr_faces_[k] = 0;
        for (int a = 0; a < 3; ++a) nbr_faces_[k] |= d[a] < 0 ? 1u << (2 * a) : d[a] > 0 ? 1u << (2 * a + 1) : 0u;
        half_len_[k] = 0.5 * res_ * std::sqrt(double(dx * dx + dy * dy + dz * dz));
        ++k;
      }
  // The cells a step passes by: every corner of the unit square or cube it spans but its two ends,
  // as indices into nbr_ ({0, d} repeats 0 when d = 0, so a corner can come up twice).
  k = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        passed_count_[k] = 0;
        for (int cz : {0, dz})
          for (int cy : {0, dy})
            for (int cx : {0, dx}) {
              const int64_t corner = Delta(cx, cy, cz);
              if (corner == 0 || corner == nbr_[k]) continue;
              const int j = static_cast<int>(std::find(nbr_, nbr_ + 26, corner) - nbr_);
              int* const end = passed_[k] + passed_count_[k];
              if (std::find(passed_[k], end, j) == end) passed_[k][passed_count_[k]++] = j;
            }
        ++k;
      }
}

// Known and occupied from the tree's leaves over the window (a coarse leaf sets every cell it
// covers). Border cells need no marking: every cell outside the passable box starts as
// default_border_.
void DStarPlus::ReadCellStates(const octomap::OcTree& tree) {
  const Vec3i lo = lo_, hi = lo_ + dims_ - Vec3i::Ones();
  const octomap::OcTreeKey kmin(lo.x(), lo.y(), lo.z()), kmax(hi.x(), hi.y(), hi.z());
  for (auto it = tree.begin_leafs_bbx(kmin, kmax), end = tree.end_leafs_bbx(); it != end; ++it) {
    const octomap::OcTreeKey key = it.getKey();
    const int size = 1 << (tree.getTreeDepth() - it.getDepth());
    const int half = size / 2;
    Vec3i a, b;
    for (int i = 0; i < 3; ++i) {
      a[i] = std::max(lo[i], size == 1 ? int(key[i]) : int(key[i]) - half);
      b[i] = std::min(hi[i], size == 1 ? int(key[i]) : int(key[i]) + half - 1);
    }
    const uint8_t s = kKnown | (tree.isNodeOccupied(*it) ? kOccupied : 0);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) Mut(IdOf({x, y, z})).state |= s;
  }
}

// Calls f(id, cell) for every stored cell, brick by brick in allocation order, in id order within
// a brick. f must not allocate bricks.
template <class F>
void DStarPlus::ForEachStoredCell(F&& f) {
  for (size_t bi = 0, nb = bricks_.size(); bi < nb; ++bi) {
    const Vec3i base = brick_coords_[bi] * kBrickEdge;
    for (int lz = 0; lz < kBrickEdge; ++lz)
      for (int ly = 0; ly < kBrickEdge; ++ly)
        for (int lx = 0; lx < kBrickEdge; ++lx) {
          const CellId id = IdOf(base + Vec3i(lx, ly, lz));
          f(id, bricks_[bi][LocalOf(id)]);
        }
  }
}

// unseen_surfaces: occupied neighbour counts in aux, then the suspect cells.
void DStarPlus::MarkSuspectCells() {
  std::vector<CellId> occupied, known;
  ForEachStoredCell([&](CellId id, const Cell& cell) {
    if (cell.state & kOccupied) occupied.push_back(id);
    if ((cell.state & (kKnown | kOccupied | kBorder)) == kKnown) known.push_back(id);
  });
  for (CellId c : occupied)
    for (int j = 0; j < 26; ++j) ++Mut(c + static_cast<CellId>(nbr_[j])).aux;
  for (CellId c : known)
    if (IsSuspect(c)) Mut(c).aux |= kSuspect;
}

// Risk (d2) and clearance (body) from every occupied cell, near from every suspect one.
void DStarPlus::SpreadRiskAndClearance() {
  std::vector<CellId> occupied, suspect;
  ForEachStoredCell([&](CellId id, const Cell& cell) {
    if (cell.state & kOccupied)
      occupied.push_back(id);
    else if (opt_.unseen_surfaces && (cell.aux & kSuspect))
      suspect.push_back(id);
  });
  for (CellId c : occupied)
    for (const Offset& o : offsets_) {
      Cell& m = Mut(c + static_cast<CellId>(o.delta));
      if (o.in_body) ++m.body;
      if (o.in_risk && o.d2 < m.d2) m.d2 = o.d2;
    }
  for (CellId c : suspect) {
    ++Mut(c).near;
    for (const Offset& o : offsets_)
      if (o.in_body) ++Mut(c + static_cast<CellId>(o.delta)).near;
  }
}

// The window over the known extent (need_lo_, need_hi_) plus the margin and the border, within
// the key range; the passable box and the brick table laid over it.
void DStarPlus::SetWindow() {
  const int margin = static_cast<int>(std::ceil(opt_.window_margin_m / res_));
  Vec3i hi;
  for (int i = 0; i < 3; ++i) {
    lo_[i] = std::max(0, need_lo_[i] - margin - border_);
    hi[i] = std::min(kKeyMax, need_hi_[i] + margin + border_);
  }
  dims_ = hi - lo_ + Vec3i::Ones();
  num_cells_ = size_t(dims_.x()) * size_t(dims_.y()) * size_t(dims_.z());
  ++reallocations_;
  SetPassableBox();
  LayOutBrickTable();
}

// The first window: it covers the known extent (need_lo_, need_hi_) plus the margin and the
// border; the tree is read over it, then risk, clearance, suspects and every stored cell's cost.
void DStarPlus::BuildFirst(const octomap::OcTree& tree) {
  const int r = opt_.risk_voxels;
  const double body_vox = opt_.vehicle_radius_m / res_;
  const int rb = static_cast<int>(std::ceil(body_vox));
  const int reach = std::max(r, rb);
  // unseen_surfaces: a changed cell decides whether cells up to two layers away are suspect, and
  // a suspect cell marks its clearance ball: two more layers of border keep those in the window.
  border_ = reach + 1 + (opt_.unseen_surfaces ? 2 : 0);
  SetWindow();
  BuildOffsets(r, body_vox, reach, opt_.clearance_from == "centre");
  ReadCellStates(tree);
  if (opt_.unseen_surfaces) MarkSuspectCells();
  SpreadRiskAndClearance();
  for (const auto& [code, box] : return_boxes_) MarkReturnBox(box);
  ForEachStoredCell([&](CellId, Cell& cell) { cell.cost = ComputeCost(cell); });
}

// The window grown to the known extent plus the margin. Nothing is re-read: every stored cell's
// state, risk and clearance are kept up to date wherever it lies. What changes is which cells are
// border: the stored cells that enter the passable box get their cost (and become dirty), and so
// do the cells just outside the old passable box beside a cell with a finite g, whose rhs may fall
// now (every other new cell has no finite neighbour, so the search has nothing to repair there).
void DStarPlus::Grow() {
  const Vec3i old_lo = in_lo_, old_hi = in_hi_;
  SetWindow();
  auto inside = [](const Vec3i& k, const Vec3i& a, const Vec3i& b) {
    return (k.array() >= a.array()).all() && (k.array() <= b.array()).all();
  };
  std::vector<CellId> entered, edge;
  for (size_t bi = 0, nb = bricks_.size(); bi < nb; ++bi) {
    const Vec3i base = brick_coords_[bi] * kBrickEdge, top = base + Vec3i::Constant(kBrickEdge - 1);
    // Bricks wholly inside the old passable box (less its outer layer) hold neither kind of cell.
    if (inside(base, old_lo + Vec3i::Ones(), old_hi - Vec3i::Ones()) &&
        inside(top, old_lo + Vec3i::Ones(), old_hi - Vec3i::Ones()))
      continue;
    for (int lz = 0; lz < kBrickEdge; ++lz)
      for (int ly = 0; ly < kBrickEdge; ++ly)
        for (int lx = 0; lx < kBrickEdge; ++lx) {
          const Vec3i k = base + Vec3i(lx, ly, lz);
          const bool was = inside(k, old_lo, old_hi);
          if (!was && inside(k, in_lo_, in_hi_)) entered.push_back(IdOf(k));
          if (was && !inside(k, old_lo + Vec3i::Ones(), old_hi - Vec3i::Ones()) &&
              std::isfinite(bricks_[bi][LocalOf(IdOf(k))].g))
            edge.push_back(IdOf(k));
        }
  }
  for (CellId c : entered) {
    Cell& cell = Mut(c);
    cell.state &= ~kBorder;
    SetCost(c, ComputeCost(c));
  }
  if (!searching_) return;
  for (CellId c : edge)
    for (int k = 0; k < 26; ++k) {
      const CellId n = c + static_cast<CellId>(nbr_[k]);
      const Vec3i q = KeyOf(n);
      if (inside(q, old_lo, old_hi) || !inside(q, in_lo_, in_hi_)) continue;
      MarkDirty(n, Mut(n));
    }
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

void DStarPlus::HeapPush(CellId cell, Cell& c, double k1, double k2) {
  heap_.push_back({k1, k2, cell});
  c.heap_pos = static_cast<int32_t>(heap_.size() - 1);
  HeapSiftUp(heap_.size() - 1);
}

void DStarPlus::HeapUpdate(Cell& c, double k1, double k2) {
  const size_t i = static_cast<size_t>(c.heap_pos);
  const HeapEntry old = heap_[i];
  heap_[i].k1 = k1;
  heap_[i].k2 = k2;
  if (Less(heap_[i], old))
    HeapSiftUp(i);
  else
    HeapSiftDown(i);
}

void DStarPlus::HeapRemove(Cell& c) {
  const size_t i = static_cast<size_t>(c.heap_pos);
  c.heap_pos = -1;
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

double DStarPlus::Heuristic(CellId a, CellId b) const {
  const Vec3i d = (KeyOf(a) - KeyOf(b)).cwiseAbs();
  int v[3] = {d.x(), d.y(), d.z()};
  std::sort(v, v + 3);  // v[2] >= v[1] >= v[0]
  constexpr double kS2 = 1.4142135623730951, kS3 = 1.7320508075688772;
  const double octile = kS3 * v[0] + kS2 * (v[1] - v[0]) + (v[2] - v[1]);
  // Slightly shrunk so rounding of the edge costs can never make it inadmissible (g and rhs are
  // doubles, whose rounding is far below this slack; see the header).
  return octile * res_ * h_scale_ * (1.0 - 1e-6);
}

void DStarPlus::Key(CellId u, const Cell& cell, double* k1, double* k2) const {
  const double m = std::min(cell.g, cell.rhs);
  *k1 = m + Heuristic(last_start_, u) + km_;
  *k2 = m;
}

void DStarPlus::UpdateVertex(CellId u, Cell& cell) {
  const bool in_heap = cell.heap_pos >= 0;
  if (cell.g != cell.rhs) {
    double k1, k2;
    Key(u, cell, &k1, &k2);
    if (in_heap)
      HeapUpdate(cell, k1, k2);
    else
      HeapPush(u, cell, k1, k2);
  } else if (in_heap) {
    HeapRemove(cell);
  }
}

template <bool kCentre>
double DStarPlus::MinSuccessorT(CellId u, float cost_u) const {
  double best = kInf;
  if (cost_u == kInfF) return best;
  const Around around = AroundOf(u);
  for (int k = 0; k < 26; ++k) {
    const Cell& n = Neighbour(around, u, k);
    if (!StepClear<kCentre>(around, u, k)) continue;
    const double v = EdgeCost(cost_u, n.cost, k) + n.g;
    if (v < best) best = v;
  }
  return best;
}

size_t DStarPlus::IsolatedComponentSize(CellId start, CellId goal, size_t cap) {
  // Breadth-first over passable cells (the border layers are impassable, so no bounds checks).
  // A cell of a stored brick is marked visited by its kProbe bit; one of a brick never written
  // (unknown space) in probe_unstored_, so the probe allocates no brick.
  probe_.clear();
  probe_unstored_.clear();
  auto visit = [&](CellId c) {
    const int32_t b = BrickOf(c);
    if (b >= 0)
      bricks_[size_t(b)][LocalOf(c)].state |= kProbe;
    else
      probe_unstored_.insert(c);
    probe_.push_back(c);
  };
  visit(start);
  bool met = start == goal;
  size_t head = 0;
  while (!met && head < probe_.size() && probe_.size() <= cap) {
    const CellId u = probe_[head++];
    const Around around = AroundOf(u);
    for (int k = 0; k < 26; ++k) {
      const CellId v = u + static_cast<CellId>(nbr_[k]);
      const Cell& cv = Neighbour(around, u, k);
      if ((cv.state & kProbe) || cv.cost == kInfF) continue;
      // An unstored cell reads as default_inside_ (the border's default is impassable).
      if (&cv == &default_inside_ && probe_unstored_.count(v)) continue;
      if (v == goal) {
        met = true;
        break;
      }
      visit(v);
    }
  }
  const bool isolated = !met && head == probe_.size();
  for (CellId c : probe_) {
    const int32_t b = BrickOf(c);
    if (b >= 0) bricks_[size_t(b)][LocalOf(c)].state &= ~kProbe;
  }
  return isolated ? probe_.size() : 0;
}

void DStarPlus::Touch(CellId c, Cell& cell) {
  if (cell.state & kTouched) return;
  cell.state |= kTouched;
  touched_.push_back(c);
}

void DStarPlus::ClearSearchValues() {
  // Every cell with a finite g or rhs is in touched_ (rhs is made finite only through Touch, and g
  // only by copying a finite rhs), so resetting those restores the all-infinite state.
  if (opt_.lazy_reset) {
    for (CellId c : touched_) {
      Cell& cell = Mut(c);
      cell.g = cell.rhs = kInf;
    }
  } else {
    for (auto& brick : bricks_)
      for (size_t i = 0; i < kBrickCells; ++i) brick[i].g = brick[i].rhs = kInf;
  }
  for (CellId c : touched_) Mut(c).state &= ~kTouched;
  touched_.clear();
}

void DStarPlus::InitSearch(CellId start, CellId goal) {
  ClearSearchValues();
  for (const HeapEntry& e : heap_) Mut(e.cell).heap_pos = -1;
  heap_.clear();
  for (CellId c : dirty_) Mut(c).state &= ~kDirty;
  dirty_.clear();
  km_ = 0.0;
  last_start_ = start;
  goal_ = goal;
  searching_ = true;
  Cell& g = Mut(goal);
  g.rhs = 0.0;
  Touch(goal, g);
  HeapPush(goal, g, Heuristic(start, goal), 0.0);
}

void DStarPlus::ResetSearch() {
  if (!searching_) return;
  for (const HeapEntry& e : heap_) Mut(e.cell).heap_pos = -1;
  heap_.clear();
  for (CellId c : dirty_) Mut(c).state &= ~kDirty;
  dirty_.clear();
  searching_ = false;
}

void DStarPlus::ProcessDirty() {
  std::vector<CellId> work;
  work.reserve(dirty_.size() * 4);
  auto add = [&](CellId u) {
    Cell& cell = Mut(u);
    if (cell.state & (kMark | kBorder)) return;
    cell.state |= kMark;
    work.push_back(u);
  };
  for (CellId c : dirty_) {
    Cell& cell = Mut(c);
    cell.state &= ~kDirty;
    if (cell.cost == kInfF) {
      // Impassable now: every edge at c is +inf, so its own g is never used again.
      cell.g = cell.rhs = kInf;
      if (cell.heap_pos >= 0) HeapRemove(cell);
    } else {
      add(c);
    }
    if (cell.state & kBorder) continue;
    const Around around = AroundOf(c);
    for (int k = 0; k < 26; ++k)
      if (Neighbour(around, c, k).cost != kInfF) add(c + static_cast<CellId>(nbr_[k]));
  }
  dirty_.clear();
  for (CellId u : work) {
    Cell& cell = Mut(u);
    cell.state &= ~kMark;
    if (u != goal_) {
      cell.rhs = MinSuccessor(u, cell.cost);
      if (cell.rhs != kInf) Touch(u, cell);
    }
    UpdateVertex(u, cell);
  }
}

bool DStarPlus::ChangeNearGoal(CellId start) const {
  if (opt_.restart_g_fraction <= 0.0 || dirty_.empty()) return false;
  const Cell& s = At(start);
  const double gs = std::min(s.g, s.rhs);
  if (!std::isfinite(gs)) return false;  // the old search never reached the start: repair
  const double threshold = opt_.restart_g_fraction * gs;
  for (CellId c : dirty_) {
    const Cell& cell = At(c);
    if (std::min(cell.g, cell.rhs) < threshold) return true;
  }
  return false;
}

template <bool kCentre>
size_t DStarPlus::ComputeShortestPathT(size_t max_expansions, bool* capped) {
  const CellId s = last_start_;
  size_t expansions = 0;
  *capped = false;
  while (!heap_.empty()) {
    const HeapEntry top = heap_[0];
    double ks1, ks2;
    const Cell& cs = At(s);
    Key(s, cs, &ks1, &ks2);
    const bool top_lower = top.k1 < ks1 || (top.k1 == ks1 && top.k2 < ks2);
    if (!top_lower && !(cs.rhs > cs.g)) break;
    const CellId u = top.cell;
    Cell& cu = Mut(u);
    double kn1, kn2;
    Key(u, cu, &kn1, &kn2);
    if (top.k1 < kn1 || (top.k1 == kn1 && top.k2 < kn2)) {
      HeapUpdate(cu, kn1, kn2);
      continue;
    }
    if (expansions >= max_expansions) {
      *capped = true;
      break;
    }
    ++expansions;
    const float cost_u = cu.cost;
    if (cu.g > cu.rhs) {
      cu.g = cu.rhs;
      HeapRemove(cu);
      const double gu = cu.g;
      const Around around = AroundOf(u);
      for (int k = 0; k < 26; ++k) {
        const CellId p = u + static_cast<CellId>(nbr_[k]);
        const Cell& cp = Neighbour(around, u, k);
        if (cp.cost == kInfF || p == goal_ || !StepClear<kCentre>(around, u, k)) continue;
        const double v = EdgeCost(cost_u, cp.cost, k) + gu;  // symmetric: c(p, u) == c(u, p)
        if (v < cp.rhs) {
          Cell& mp = Mut(p);
          if (mp.rhs == kInf) Touch(p, mp);
          mp.rhs = v;
          UpdateVertex(p, mp);
        }
      }
    } else {
      const double g_old = cu.g;
      cu.g = kInf;
      const Around around = AroundOf(u);
      for (int k = 0; k < 26; ++k) {
        const CellId p = u + static_cast<CellId>(nbr_[k]);
        const Cell& cp = Neighbour(around, u, k);
        if (cp.cost == kInfF || p == goal_ || !StepClear<kCentre>(around, u, k)) continue;
        const double v = EdgeCost(cost_u, cp.cost, k) + g_old;
        if (cp.rhs == v) {
          Cell& mp = Mut(p);
          mp.rhs = MinSuccessorT<kCentre>(p, mp.cost);
          UpdateVertex(p, mp);
        }
      }
      UpdateVertex(u, Mut(u));  // rhs(u) does not depend on g(u)
    }
  }
  return expansions;
}

template <bool kCentre>
bool DStarPlus::ExtractPathT(std::vector<CellId>* cells) const {
  cells->clear();
  CellId cur = last_start_;
  cells->push_back(cur);
  const size_t max_steps = num_cells_;
  while (cur != goal_) {
    double best = kInf;
    CellId next = cur;
    const float cost_cur = At(cur).cost;
    const Around around = AroundOf(cur);
    for (int k = 0; k < 26; ++k) {
      const CellId n = cur + static_cast<CellId>(nbr_[k]);
      const Cell& cn = Neighbour(around, cur, k);
      if (!StepClear<kCentre>(around, cur, k)) continue;
      const double v = EdgeCost(cost_cur, cn.cost, k) + cn.g;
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

template <bool kCentre>
double DStarPlus::SegmentCostT(const Vec3& a, const Vec3& b) const {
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
    return At(IdOf(q + lo_)).cost;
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
  std::vector<Vec3i> crossed;     // kCentre: the cells the segment runs through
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
      if constexpr (kCentre) crossed.push_back(cell);
    }
    if (t_next >= 1.0) break;
    t = t_next;
    cell[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
  if constexpr (kCentre)
    if (!SegmentClearOfRock(pa, pb, crossed)) return kInf;
  return total;
}

// Every point of the segment inside a crossed cell lies within the radius of a rock voxel only if
// that voxel is in the cell's box-to-box clearance ball, so those are the voxels to test. The
// distance from a point moving along a segment to a box is convex in the segment's parameter, so
// a ternary search finds its least value.
bool DStarPlus::SegmentClearOfRock(const Vec3& pa, const Vec3& pb, const std::vector<Vec3i>& cells) const {
  const double body_vox = opt_.vehicle_radius_m / res_;
  std::vector<CellId> tested;
  for (const Vec3i& c : cells) {
    const CellId id = IdOf(c + lo_);
    for (const int64_t delta : box_ball_) {
      const CellId q = id + static_cast<CellId>(delta);
      if (!(At(q).state & kOccupied) || std::find(tested.begin(), tested.end(), q) != tested.end()) continue;
      tested.push_back(q);
      const Vec3 lo = (KeyOf(q) - lo_).cast<double>(), hi = lo + Vec3::Ones();
      auto dist = [&](double t) {
        const Vec3 p = pa + (pb - pa) * t;
        return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
      };
      double a = 0.0, b = 1.0;
      for (int i = 0; i < 60; ++i) {
        const double m1 = a + (b - a) / 3.0, m2 = b - (b - a) / 3.0;
        if (dist(m1) < dist(m2))
          b = m2;
        else
          a = m1;
      }
      if (std::min({dist(a), dist(0.0), dist(1.0)}) < body_vox) return false;
    }
  }
  return true;
}

double DStarPlus::PolylineCost(const std::vector<Vec3>& points) const {
  double total = 0.0;
  for (size_t i = 1; i < points.size(); ++i) total += SegmentCost(points[i - 1], points[i]);
  return total;
}

void DStarPlus::Postprocess(const std::vector<CellId>& cells, PlanResult* r) const {
  const size_t n = cells.size();
  std::vector<Vec3> pts(n);
  std::vector<double> prefix(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    pts[i] = CenterOf(cells[i]);
    if (i > 0) {
      const Vec3i step = KeyOf(cells[i]) - KeyOf(cells[i - 1]);
      const double len = res_ * step.cast<double>().norm();
      prefix[i] = prefix[i - 1] + 0.5 * len * (double(At(cells[i - 1]).cost) + double(At(cells[i]).cost));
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
  CellId s, g;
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
  if (At(s).cost == kInfF) {
    r.status = PlanResult::kStartBlocked;
    r.message = (At(s).state & kOccupied) ? "start cell is occupied"
                : (At(s).state & kKnown)  ? "start cell is within the vehicle radius of an occupied cell"
                                          : "start cell is unknown and unknown_passable is false";
    return r;
  }
  if (At(g).cost == kInfF) {
    r.status = PlanResult::kGoalBlocked;
    r.message = (At(g).state & kOccupied) ? "goal cell is occupied"
                : (At(g).state & kKnown)  ? "goal cell is within the vehicle radius of an occupied cell"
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
  if (At(s).rhs == kInf) {
    r.status = PlanResult::kUnreachable;
    r.message = "goal not reachable from start: the search from the goal exhausted its component after " +
                std::to_string(r.expansions) + " expansions";
    return r;
  }
  std::vector<CellId> cells;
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
