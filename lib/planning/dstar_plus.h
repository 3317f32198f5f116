// D*+: the risk-aware global path planner REF uses to reach the next best frontier and to fly home.
//
// What it is: D* Lite (Koenig & Likhachev 2002, the optimised version of their Figure 4) on a
// 26-connected grid of voxels taken from an octomap::OcTree, with the D*+ cost model of
// Karlsson et al. 2022 (LTU-RAI/Dsp): a free cell costs 1, an unknown cell is passable at
// `unknown_cost` (10000), an occupied cell is impassable, and a cell with an occupied cell within
// `risk_voxels` (a cube of half-width risk, as in Dsp) costs risk_cost / (d² + 2) instead of 1 — d²
// the squared voxel offset to the nearest such occupied cell — plus unknown_cost if it is also
// unknown. On top of Dsp, the vehicle's body is kept clear: a cell is impassable when any point of
// it is closer than vehicle_radius_m to any point of an occupied voxel, i.e. when the gap between
// the two voxel boxes, res·‖max(|d_i| − 1, 0)‖ for the voxel offset d, is below the radius.
// Why boxes and not centres: the wall an occupied voxel stands for can lie anywhere inside it (up
// to res·√3/2 from its centre), and the vehicle flies anywhere inside a passable cell (shortcut
// segments and controller tracking, not only cell centres). With box-to-box clearance every point
// of every passable cell has the full radius to the mapped rock, so any path that crosses passable
// cells only (the grid path and the shortcut segments both do) keeps the body clear of the map.
// The price is width: at 0.5 m and a 0.4 m radius the 26 neighbours of an occupied voxel are
// blocked, so an axis-aligned passage needs 3 free voxels between its walls (1.5 m, as with a
// centre-to-centre rule), a diagonal one a little more; at 0.3 m a passage needs 5 free voxels
// (1.5 m) instead of 3. (A centre-distance rule, centre distance below radius + res/2, would let a
// cell edge-adjacent to an occupied voxel be passable at 0.5 m although its centre is 0.35 m from
// that voxel: thinner than the vehicle.)
//
// Clearance from the cell's centre (clearance_from = centre; this implementation's option): once
// half a voxel exceeds the radius (0.9 m voxels, a 0.4 m body) the box rule closes every cell
// beside rock although a body at its centre clears it. Under the option a cell is passable when
// its centre keeps the radius from every occupied voxel's box, a diagonal step only when every
// other cell of the unit square or cube it spans is passable too (StepClear: then the segment
// between the two centres keeps the radius from every rock voxel), and a shortcut segment only
// when it keeps the radius from every occupied voxel near the cells it crosses (SegmentCost). The
// flown path keeps the radius along its centre line; what it does not have is the box rule's
// slack for the controller's tracking error, which is half a voxel less the radius beside a wall.
//
// Returns in free voxels (return_clearance, off by default; this implementation's addition): OctoMap
// carves a voxel free when more rays pass through it than end in it, so a voxel holding the top of
// a floor grazed by rays from afar (or a wall's face, or the rim of a ledge) can be called free
// although the LiDAR's returns lie in it: rock in a free voxel, which the occupied-box clearance
// cannot see. AddReturns keeps, for every voxel that ever held a return, the bounding box of its
// returns (measured points, noise included), and a cell any point of which is closer than
// vehicle_radius_m to that box is impassable, for the rest of the mission (rock does not move).
// The box of a voxel's returns lies inside the voxel, so for an occupied voxel the occupied-box
// rule already covers it; it matters once the voxel turns free. Only returns are evidence: free
// space carved by a ray never clears it.
//
// Unseen floors and ceilings (unseen_surfaces, on by default, see the option; this implementation's
// addition): a "suspect" cell is a free cell right over or under an unknown cell that has an
// occupied 26-neighbour. The VLP-16 sees +-15 deg, so the floor right below the vehicle (and the
// ceiling above) is never in view from close by, and rays that graze a floor from afar carve its
// voxel free when only the voxel's upper part is empty: the lowest free voxel over unknown space
// beside rock can hold rock up to its top, and a body at the centre of the cell above such a voxel
// can be closer to that floor than its radius (or, the mirror case, to a ceiling). A suspect cell
// costs what it would if it were unknown, and every other known cell within vehicle_radius_m of its
// box (its clearance ball) at least unseen_surface_cost: paths keep clear of unseen surfaces where
// there is another way, and still pass them where there is none. (They are not impassable like
// rock: that would close the passages whose floor no scan has seen, and D*+ would route goals
// beyond them through unknown space, which the mission gives up at the first blind edge.) Such
// cells are frontiers the sensor can never clear, so the mission moves a goal near one to the
// nearest cell clear of them (planning/dstar_queries.h NearestPassableCell, NearUnseenSurface()). A cell's
// suspect status depends on the cells over and under it and their neighbours, so UpdateMap
// re-decides it for the columns around every changed cell.
//
// Edge convention (this implementation's choice; the Dijkstra oracle in the tests uses the same):
// the edge between 26-neighbours u and v costs |u − v| (metres) × (cost(u) + cost(v)) / 2, i.e. the
// line integral of the cell cost along the segment between the two cell centres (half of it lies in
// each cell). It is symmetric, so the cost of a path does not depend on the direction flown, and it
// is the same measure the shortcutting uses (cost of a straight segment = Σ length-in-cell × cost).
//
// Incremental: UpdateMap() takes the keys a scan changed, updates the cell states, the risk and
// clearance neighbourhoods and the costs, and records the affected vertices; the next Plan() with
// the same goal cell repairs the search (km bookkeeping for the moving start) instead of searching
// again. A different goal cell restarts the search, since D* Lite is rooted at the goal.
//
// Storage: the window (an axis-aligned box of cells in octree-key space that grows with the known
// map) is the planner's world: cells outside its interior are impassable and never expanded. The
// cells are stored in bricks of 8 x 8 x 8, allocated when a cell of the brick is first written; a
// cell of a brick never written holds the default (unknown, no rock near, g = rhs = +inf). So the
// memory grows with what the map and the searches touched (about 32 bytes per cell of a written
// brick, see GridBytes()), not with the window, and growing the window costs the bricks of its
// new border, not a re-read of the window. A cell's id is its octree key packed into one integer
// (x | y << 21 | z << 42), so a neighbour is a constant id offset and ids order cells as a
// row-major index over any window would; the open list is an indexed binary heap whose positions
// live in the cells. There are no hash maps on the hot path.
//
// What it is not: not thread safe (one planner per thread; its const queries too, which keep a
// lookup cache); not an any-angle planner (shortcutting is a post-process that never raises the
// risk-aware cost); it does not smooth for dynamics (the controller does). Not a general octree
// planner: the cells are the finest octree resolution.
//
// Numerics: g and rhs are doubles. With floats the repair can fail ("path extraction failed" where
// a fresh search finds a path): g reaches 1e4..1e6 (risk and unknown costs), where a float's
// rounding (about 6e-8 × g) exceeds the slack that keeps keys strictly ordered along a shortest
// path (the heuristic is shrunk by 1e-6 × h, h in metres), so a stale successor can be left
// unexpanded with a key just above the start's and the path read through it.
#pragma once

#include <octomap/OcTree.h>
#include <octomap/OcTreeKey.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/geometry.h"
#include "core/options.h"

namespace cb::planning {

/// The scenario's `path_planner:` block.
struct DStarPlusOptions {
  // The help string of each key in Visit() is its user-facing documentation (`cavebench options`);
  // a comment here only adds why. Fields without a Visit() entry are set in code only: the scenario
  // derives vehicle_radius_m from vehicle.radius_m (sim/mission_setup.cc), and the search's own
  // tuning (isolation_probe_cells, restart_g_fraction, lazy_reset) is for library users and
  // apps/bench/planning_bench.cc, not a scenario key.
  int risk_voxels = 2;         // Dsp's default
  double risk_cost = 10000.0;  // Dsp uses its unknown cost
  // Unknown space is passable but dear, so a frontier goal in unknown space can still be reached.
  double unknown_cost = 10000.0;
  bool unknown_passable = true;
  /// Vehicle radius (m): a cell any point of which is closer than vehicle_radius_m to any point of
  /// an occupied voxel is impassable (box-to-box clearance, see the header).
  double vehicle_radius_m = 0.4;
  // What the body at a cell must keep vehicle_radius_m from occupied voxels (and from suspect cells'
  // clearance balls): "cell" (every point of the cell: box-to-box) or "centre" (the cell's centre,
  // with the diagonal-step and shortcut checks of the header). This implementation's option, "cell"
  // by default. At 0.5 m and a 0.4 m radius the two differ in the corner neighbours only (0.43 m
  // from the centre).
  std::string clearance_from = "cell";
  // The body keeps vehicle_radius_m from the returns (AddReturns) of every voxel that ever held
  // one, whatever the map calls the voxel now (see the header). This implementation's rule, off by
  // default: on the LTU cave's paper table it left the runs with a contact as they were
  // (docs/safety.md).
  bool return_clearance = false;
  // Why: rays that graze a floor carve its voxel free when only the voxel's upper part is empty,
  // and the sensor never sees the floor right below it (a VLP-16 sees +-15 deg), so the lowest free
  // voxel over the unknown space beside mapped rock can hold the floor up to its top, unseen, and a
  // path through the cell above it passes closer to that floor than the vehicle radius. The
  // mission moves a goal near such a cell to the nearest cell clear of them. On by default: it
  // trades some explored volume (paths keep away from unseen surfaces) for fewer grazes, which
  // scenarios/safety_sweep.yaml counts with and without it.
  bool unseen_surfaces = true;
  // A third of unknown_cost: a known way past an unseen floor is taken before one through unknown
  // space, any clear way before either; it is what D*+'s risk model gives a cell with rock one
  // voxel away (risk_cost / 3), as if the suspect were rock.
  double unseen_surface_cost = 10000.0 / 3.0;
  // Hitting it returns kExpansionLimit; the search state is kept, so a later Plan() continues it.
  int64_t max_expansions = 4'000'000;
  /// Before searching, a breadth-first walk over passable cells from the start, up to this many
  /// cells: when it exhausts the start's component without meeting the goal, the goal is reported
  /// unreachable at once (PlanResult::start_isolated) instead of after the search from the goal
  /// has exhausted the goal's component, which takes in all passable unknown space of the window
  /// (millions of expansions for a vehicle boxed in a pocket). A walk far cheaper than a search;
  /// 0 disables it.
  int64_t isolation_probe_cells = 8192;
  /// Repair policy for a change near the goal. D* Lite is rooted at the goal, so a change at a
  /// cell with a small g (cost to the goal) invalidates most of the search tree, and repairing it
  /// (raising, then lowering g over that tree) can cost more than a fresh search. When > 0, a Plan
  /// with the same goal restarts instead of repairing if a changed cell's previous g is below
  /// restart_g_fraction × g(start). 0 always repairs, and is the default, because the policy
  /// mostly misfires: with the risk-aware costs g(start) is often dominated by the start cell's own
  /// risk cost, so a fraction such as 0.25 of g(start) exceeds the g of the cells a scan changed
  /// right beside the vehicle, and those changes restart the search where a repair is cheap.
  /// apps/bench/planning_bench.cc measures it: BM_CaveScanRepairPolicy against BM_CaveScanRepair,
  /// BM_RepairAfterChangePolicy, and BM_RepairFarChange{,Policy} for the change near the goal it
  /// is meant for.
  double restart_g_fraction = 0.0;
  /// How a restart (a new goal cell, ResetSearch, the repair policy) clears the previous search.
  /// D* Lite is rooted at the goal, so a new goal invalidates every g and rhs; what is kept is the
  /// window and the cost, risk and clearance fields. true: the cells whose rhs the search made
  /// finite are listed as it runs, and only those are reset, so a restart costs O(cells the last
  /// search touched) instead of O(stored cells); false: g and rhs are filled over every stored cell (the
  /// plain alternative; BM_CaveGoalChange{Lazy,Fill} measure both). The search, and so every
  /// result, is the same either way.
  bool lazy_reset = true;
  bool shortcut = true;
  double waypoint_spacing_m = 1.5;
  // Unknown space within the margin is passable, so a search may store the bricks it reaches
  // there (GridBytes()).
  double window_margin_m = 6.0;
  Vec3 initial_window_min_m = Vec3::Zero();
  Vec3 initial_window_max_m = Vec3::Zero();
  /// The exploration bounds (m): when min < max on every axis, their outside is kept clear as
  /// mapped rock is: a cell any point of which is closer than vehicle_radius_m to the outside of
  /// the bounds (or lies outside them) is impassable and never expanded, as the window's border.
  /// So no path leaves them and the body, tracking a path, stays inside them. Not a scenario key:
  /// the mission sets it from the world's bounds. Empty (no limit) by default.
  Aabb bounds;

  template <class V>
  void Visit(V& v) {
    v("risk_voxels", risk_voxels,
      "half-width (voxels) of the cube around each occupied cell in which free cells carry the risk cost; 0 = no "
      "risk zone",
      Check::Range(0, 8));
    v("risk_cost", risk_cost, "numerator of the risk cost risk_cost/(d^2+2)", Check::NonNegative());
    v("unknown_cost", unknown_cost, "cost per metre of path through unknown cells", Check::NonNegative());
    v("unknown_passable", unknown_passable,
      "unknown cells may be traversed at all (false: unknown is treated as occupied, no risk around it)");
    v("return_clearance", return_clearance,
      "the body keeps the vehicle radius from every return the map was given, in voxels the map calls free too "
      "(project's rule, off by default: from occupied voxels only)");
    v("clearance_from", clearance_from,
      "project's option: the body at a cell keeps the vehicle radius from occupied voxels from every point of the "
      "cell (cell, box to box) or from the cell's centre (centre, centre to box; opens coarse maps whose voxels are "
      "wider than the body)",
      Check::OneOf({"cell", "centre"}));
    v("unseen_surfaces", unseen_surfaces,
      "project's own rule (every planner): paths keep clear of free cells over or under unknown cells beside rock "
      "where they can (unseen floors, ceilings), and a goal near one is moved to the nearest clear cell; false = "
      "D*+'s costs only");
    v("unseen_surface_cost", unseen_surface_cost,
      "least cost per metre of a known cell within the vehicle radius of an unseen floor or ceiling",
      Check::NonNegative());
    v("max_expansions", max_expansions, "cap on vertex expansions per plan", Check::AtLeast(1));
    v("shortcut", shortcut,
      "shortcut the grid path where the straight segment does not cost more than the part it replaces");
    v("waypoint_spacing_m", waypoint_spacing_m,
      "spacing of the waypoints handed to the controller (m); corners are always kept", Check::Positive());
    v("window_margin_m", window_margin_m, "margin around the known map when the grid window grows (m)",
      Check::NonNegative());
    v("initial_window_min_m", initial_window_min_m,
      "lower corner of the first grid window (m); with initial_window_max_m, used when min < max on every axis");
    v("initial_window_max_m", initial_window_max_m, "upper corner of the first grid window (m)");
  }
};

/// What one Plan() call produced.
struct PlanResult {
  enum Status { kFound, kUnreachable, kStartBlocked, kGoalBlocked, kExpansionLimit };
  Status status = kUnreachable;
  /// The path flown: the grid path after shortcutting (cell centres, start cell first, goal cell
  /// last). Empty unless kFound.
  std::vector<Vec3> path;
  /// Points along `path` no farther apart than waypoint_spacing_m, corners included.
  std::vector<Vec3> waypoints;
  /// Risk-aware cost of `path` (line integral of cell cost, see the header); ≤ grid_cost.
  double cost = std::numeric_limits<double>::infinity();
  /// The optimal grid path (cell centres) and its cost g(start) under the edge convention.
  std::vector<Vec3> grid_path;
  double grid_cost = std::numeric_limits<double>::infinity();
  /// Vertex expansions in this call (heap pops that changed g).
  size_t expansions = 0;
  /// true when the previous search was repaired, false when it was (re)started.
  bool repaired = false;
  /// true when the search was restarted by the repair policy (restart_g_fraction) although the
  /// goal was unchanged.
  bool policy_restart = false;
  /// kUnreachable found by the isolation probe: the start's component (start_component_cells
  /// passable cells, 26-connected) does not hold the goal. The search state is left as it was.
  bool start_isolated = false;
  size_t start_component_cells = 0;
  /// Why, in words, for kUnreachable / blocked / limit ("goal cell is occupied", ...).
  std::string message;

  bool found() const { return status == kFound; }
};

const char* ToString(PlanResult::Status s);

class DStarPlus {
 public:
  explicit DStarPlus(const DStarPlusOptions& options);
  const DStarPlusOptions& options() const { return opt_; }

  /// Brings the grid up to date with `tree`. The first call reads the whole tree; later calls read
  /// only the `changed` keys (every voxel whose state changed: unknown→known or free↔occupied) and
  /// grow the window when a changed key lies outside its interior (nothing is re-read: see the
  /// header).
  void UpdateMap(const octomap::OcTree& tree, const std::vector<octomap::OcTreeKey>& changed);

  /// return_clearance: the scan's returns (world frame) that the map inserted as hits, after the
  /// UpdateMap of the same scan. Each grows the bounding box of its voxel's returns; the cells the
  /// grown box brings within vehicle_radius_m become impassable. Keyed as `tree` keys points.
  void AddReturns(const octomap::OcTree& tree, const std::vector<Vec3f>& returns);
  /// Voxels with returns (AddReturns).
  size_t return_voxels() const { return return_boxes_.size(); }

  /// A path from `start` to `goal` (world frame, m). Repairs the previous search when the goal cell
  /// is unchanged, restarts it otherwise. The first start ever planned from becomes the home
  /// position unless SetHome() was called.
  PlanResult Plan(const Vec3& start, const Vec3& goal);

  /// Home (mission start) for PlanHome(); set by the first Plan() if not set explicitly.
  void SetHome(const Vec3& home);
  bool has_home() const { return has_home_; }
  const Vec3& home() const { return home_; }

  /// A path from `from` back to the home position, through the known map.
  PlanResult PlanHome(const Vec3& from);

  /// Forgets the search (the next Plan() restarts); the map is kept.
  void ResetSearch();

  /// Risk-aware cost of the straight segment a→b: Σ over the cells it crosses (3D DDA) of length
  /// inside the cell × cell cost; +inf if it crosses an impassable cell or leaves the window.
  double SegmentCost(const Vec3& a, const Vec3& b) const {
    return from_centre_ ? SegmentCostT<true>(a, b) : SegmentCostT<false>(a, b);
  }
  /// Σ SegmentCost over consecutive points.
  double PolylineCost(const std::vector<Vec3>& points) const;

  /// Cost of the cell containing p (+inf if impassable or outside the window).
  double CellCostAt(const Vec3& p) const;
  /// unseen_surfaces: whether the cell containing p is a suspect cell or in one's clearance ball
  /// (false without the option, or outside the window).
  bool NearUnseenSurface(const Vec3& p) const;

  // Introspection, for tests and benchmarks.
  bool has_map() const { return num_cells_ > 0; }
  double resolution_m() const { return res_; }
  /// The window's interior, in metres (cells outside it do not exist for the planner).
  Aabb window_m() const;
  /// Cells of the window (most of which are never stored: see the header).
  size_t num_cells() const { return num_cells_; }
  /// Bytes of one stored cell.
  static constexpr size_t BytesPerCell() { return sizeof(Cell); }
  /// Bytes held by the grid: the allocated bricks and the window's brick table.
  size_t GridBytes() const {
    return bricks_.size() * (kBrickCells * sizeof(Cell) + sizeof(Vec3i) + sizeof(void*)) +
           brick_table_.size() * sizeof(int32_t);
  }
  /// Times the window grew (the first read included).
  int window_reallocations() const { return reallocations_; }

 private:
  // A cell id: the cell's octree key packed as x | y << 21 | z << 42 (21 bits per axis leave room
  // for the signed offsets of neighbours without a carry into the next axis).
  using CellId = uint64_t;
  static constexpr int kIdBits = 21;
  static constexpr CellId kIdMask = (CellId(1) << kIdBits) - 1;
  static constexpr int kBrickBits = 3;  // bricks of 8 x 8 x 8 cells
  static constexpr int kBrickEdge = 1 << kBrickBits;
  static constexpr size_t kBrickCells = size_t(1) << (3 * kBrickBits);
  // The bits of an id that give the cell's place inside its brick.
  static constexpr CellId kLocalBits =
      CellId(kBrickEdge - 1) | CellId(kBrickEdge - 1) << kIdBits | CellId(kBrickEdge - 1) << (2 * kIdBits);

  // Everything the planner keeps per cell (32 bytes).
  struct Cell {
    double g, rhs;     // D* Lite (double: see the header)
    float cost;        // +inf = impassable
    int32_t heap_pos;  // -1: not in the open list
    uint16_t body;     // number of occupied cells in the clearance ball
    // unseen_surfaces: number of suspect cells whose clearance ball (or self) holds the cell (16
    // bits as body: at fine resolutions a ball holds hundreds of cells).
    uint16_t near;
    uint8_t state;  // kKnown | kOccupied | kBorder | kDirty | kMark | ...
    uint8_t d2;     // min d² to an occupied cell in the risk cube, 255 = none
    // unseen_surfaces: occupied cells among the 26 neighbours (bits 0-4) and kSuspect (bit 7).
    uint8_t aux;
    uint8_t near_return;  // return_clearance: 1 where a return box lies within the radius
  };

  struct HeapEntry {
    double k1, k2;
    CellId cell;
  };
  struct Offset {
    int64_t delta;  // id offset
    uint8_t d2;     // squared voxel offset
    bool in_risk;   // inside the risk cube
    bool in_body;   // inside the clearance ball
  };

  static CellId IdOf(const Vec3i& key) {
    return CellId(key.x()) | CellId(key.y()) << kIdBits | CellId(key.z()) << (2 * kIdBits);
  }
  static Vec3i KeyOf(CellId c) {
    return {static_cast<int>(c & kIdMask), static_cast<int>((c >> kIdBits) & kIdMask),
            static_cast<int>(c >> (2 * kIdBits))};
  }
  static int64_t Delta(int dx, int dy, int dz) {
    return int64_t(dx) + int64_t(dy) * (int64_t(1) << kIdBits) + int64_t(dz) * (int64_t(1) << (2 * kIdBits));
  }
  // The brick holding c (an index into bricks_), or -1 when none was allocated.
  int32_t BrickOf(CellId c) const {
    // Consecutive lookups mostly fall in one brick (neighbours, offsets, a search's frontier): the
    // last brick found is kept (brick indices never change; a miss is not kept, since the brick
    // may be allocated next).
    const CellId brick_key = c & ~kLocalBits;
    if (brick_key == last_brick_key_) return last_brick_;
    const int bx = static_cast<int>(c & kIdMask) >> kBrickBits,
              by = static_cast<int>((c >> kIdBits) & kIdMask) >> kBrickBits,
              bz = static_cast<int>(c >> (2 * kIdBits)) >> kBrickBits;
    const unsigned x = unsigned(bx - table_lo_.x()), y = unsigned(by - table_lo_.y()), z = unsigned(bz - table_lo_.z());
    if (x >= unsigned(table_dims_.x()) || y >= unsigned(table_dims_.y()) || z >= unsigned(table_dims_.z())) return -1;
    const int32_t b = brick_table_[x + size_t(table_dims_.x()) * (y + size_t(table_dims_.y()) * z)];
    if (b >= 0) {
      last_brick_key_ = brick_key;
      last_brick_ = b;
    }
    return b;
  }
  static size_t LocalOf(CellId c) {
    constexpr CellId m = kBrickEdge - 1;
    return (c & m) | ((c >> kIdBits) & m) << kBrickBits | ((c >> (2 * kIdBits)) & m) << (2 * kBrickBits);
  }
  bool InPassableBox(CellId c) const {
    const Vec3i k = KeyOf(c);
    return (k.array() >= in_lo_.array()).all() && (k.array() <= in_hi_.array()).all();
  }
  // What the planner knows of cell c (the default of its place when its brick was never written).
  const Cell& At(CellId c) const {
    const int32_t b = BrickOf(c);
    if (b >= 0) return bricks_[size_t(b)][LocalOf(c)];
    return InPassableBox(c) ? default_inside_ : default_border_;
  }
  // Cell c for writing: its brick is allocated (every cell at its default) on first use.
  Cell& Mut(CellId c) {
    int32_t b = BrickOf(c);
    if (b < 0) b = AllocateBrick(c);
    return bricks_[size_t(b)][LocalOf(c)];
  }
  // The 26 neighbours of a cell read through its brick where they lie in it: the brick, the
  // cell's place in it, and which of the brick's six faces the cell lies on (bit 2a for the low
  // face on axis a, 2a + 1 for the high one; all six when the cell's brick was never written).
  struct Around {
    const Cell* brick;
    size_t local;
    unsigned faces;
  };
  Around AroundOf(CellId u) const {
    const int32_t b = BrickOf(u);
    if (b < 0) return {nullptr, 0, 0x3Fu};
    const size_t l = LocalOf(u);
    unsigned faces = 0;
    for (int a = 0; a < 3; ++a) {
      const size_t q = (l >> (a * kBrickBits)) & (kBrickEdge - 1);
      if (q == 0) faces |= 1u << (2 * a);
      if (q == kBrickEdge - 1) faces |= 1u << (2 * a + 1);
    }
    return {bricks_[size_t(b)].get(), l, faces};
  }
  const Cell& Neighbour(const Around& a, CellId u, int k) const {
    return (a.faces & nbr_faces_[k]) ? At(u + static_cast<CellId>(nbr_[k])) : a.brick[a.local + nbr_local_[k]];
  }
  int32_t AllocateBrick(CellId c);
  template <class F>
  void ForEachStoredCell(F&& f);
  // Re-lays the brick table over the current window (bricks keep their cells).
  void LayOutBrickTable();

  // Window and cost model.
  void SetWindow();
  void BuildFirst(const octomap::OcTree& tree);
  void Grow();
  void BuildOffsets(int r, double body_vox, int reach, bool from_centre);
  void ReadCellStates(const octomap::OcTree& tree);
  void MarkSuspectCells();
  void SpreadRiskAndClearance();
  void ApplyChanges(const octomap::OcTree& tree, const std::vector<octomap::OcTreeKey>& changed);
  void RecomputeRisk(CellId c);
  // return_clearance: marks the cells within the radius of a voxel's return box.
  struct ReturnBox {
    Vec3f lo, hi;
  };
  void MarkReturnBox(const ReturnBox& box);
  float ComputeCost(const Cell& cell) const;
  float ComputeCost(CellId c) const { return ComputeCost(At(c)); }
  // unseen_surfaces: whether free cell c lies right over or under an unknown cell beside rock.
  bool IsSuspect(CellId c) const;
  void SetCost(CellId c, float cost);
  void MarkDirty(CellId c, Cell& cell);
  bool KeyInInterior(const Vec3i& k) const;
  bool CellOf(const Vec3& p, CellId* cell) const;
  Vec3 CenterOf(CellId c) const;
  // The passable box (in_lo_, in_hi_) of the current window: its interior, cut by the bounds.
  void SetPassableBox();

  // D* Lite.
  double Heuristic(CellId a, CellId b) const;
  double EdgeCost(float cu, float cv, int k) const { return half_len_[k] * (double(cu) + double(cv)); }
  // Whether the step from u along neighbour k may be taken: always under clearance_from = cell;
  // under centre, when every cell the step passes by is passable (a segment between two centres
  // that keep the radius from a rock voxel can come closer to it only where it cuts past a cell
  // the rock makes impassable).
  // The search's loops are instantiated for each rule (kCentre = clearance_from is centre), so the
  // default's inner loop carries no test of the option.
  template <bool kCentre>
  bool StepClear(const Around& a, CellId u, int k) const {
    if constexpr (kCentre) {
      for (int i = 0; i < passed_count_[k]; ++i)
        if (Neighbour(a, u, passed_[k][i]).cost == std::numeric_limits<float>::infinity()) return false;
    }
    return true;
  }
  // clearance_from = centre: whether the segment between a and b (continuous window cell
  // coordinates) keeps body_vox from every occupied voxel within the clearance ball of the cells
  // it passes through.
  bool SegmentClearOfRock(const Vec3& pa, const Vec3& pb, const std::vector<Vec3i>& cells) const;
  void InitSearch(CellId start, CellId goal);
  void ClearSearchValues();
  void Touch(CellId c, Cell& cell);
  size_t IsolatedComponentSize(CellId start, CellId goal, size_t cap);
  void ProcessDirty();
  bool ChangeNearGoal(CellId start) const;
  void Key(CellId u, const Cell& cell, double* k1, double* k2) const;
  void UpdateVertex(CellId u, Cell& cell);
  double MinSuccessor(CellId u, float cost_u) const {
    return from_centre_ ? MinSuccessorT<true>(u, cost_u) : MinSuccessorT<false>(u, cost_u);
  }
  size_t ComputeShortestPath(size_t max_expansions, bool* capped) {
    return from_centre_ ? ComputeShortestPathT<true>(max_expansions, capped)
                        : ComputeShortestPathT<false>(max_expansions, capped);
  }
  bool ExtractPath(std::vector<CellId>* cells) const {
    return from_centre_ ? ExtractPathT<true>(cells) : ExtractPathT<false>(cells);
  }
  template <bool kCentre>
  double MinSuccessorT(CellId u, float cost_u) const;
  template <bool kCentre>
  size_t ComputeShortestPathT(size_t max_expansions, bool* capped);
  template <bool kCentre>
  bool ExtractPathT(std::vector<CellId>* cells) const;
  template <bool kCentre>
  double SegmentCostT(const Vec3& a, const Vec3& b) const;
  void Postprocess(const std::vector<CellId>& cells, PlanResult* r) const;

  // Indexed binary heap over cells, ordered by (k1, k2, cell).
  static bool Less(const HeapEntry& a, const HeapEntry& b) {
    if (a.k1 != b.k1) return a.k1 < b.k1;
    if (a.k2 != b.k2) return a.k2 < b.k2;
    return a.cell < b.cell;
  }
  void HeapPush(CellId cell, Cell& c, double k1, double k2);
  void HeapUpdate(Cell& c, double k1, double k2);
  void HeapRemove(Cell& c);
  void HeapSiftUp(size_t i);
  void HeapSiftDown(size_t i);
  void HeapSet(size_t i, const HeapEntry& e) {
    heap_[i] = e;
    Mut(e.cell).heap_pos = static_cast<int32_t>(i);
  }

  DStarPlusOptions opt_;

  // Window: keys [lo_, lo_ + dims_) per axis. The outer border_ layers are sentinels
  // (impassable, never expanded), so neighbour offsets never leave the window.
  double res_ = 0.0;
  Vec3i lo_ = Vec3i::Zero();
  Vec3i dims_ = Vec3i::Zero();
  int border_ = 1;
  size_t num_cells_ = 0;
  int reallocations_ = 0;
  Vec3i need_lo_ = Vec3i::Zero(), need_hi_ = Vec3i::Zero();  // known extent so far (keys)
  // Keys of the cells that may be passable: the window's interior, less the cells closer than the
  // vehicle radius to the outside of the bounds. Every other cell carries kBorder.
  Vec3i in_lo_ = Vec3i::Zero(), in_hi_ = Vec3i::Constant(-1);

  // Bricks: the cells, the brick coordinates (key >> kBrickBits) of each, and the table over the
  // window's bricks (index into bricks_, -1 = none).
  std::vector<std::unique_ptr<Cell[]>> bricks_;
  std::vector<Vec3i> brick_coords_;
  std::vector<int32_t> brick_table_;
  Vec3i table_lo_ = Vec3i::Zero(), table_dims_ = Vec3i::Zero();
  Cell default_inside_{}, default_border_{};
  mutable CellId last_brick_key_ = ~CellId(0);  // BrickOf's last hit (no brick has this key)
  mutable int32_t last_brick_ = -1;

  // return_clearance: the bounding box of each voxel's returns, by packed key (k0 | k1 << 16 | k2 << 32).
  std::unordered_map<uint64_t, ReturnBox> return_boxes_;

  std::vector<Offset> offsets_;  // neighbourhood for risk and clearance, d² > 0
  int64_t nbr_[26] = {};         // 26-neighbour id offsets
  int64_t nbr_local_[26] = {};   // the offsets inside a brick
  unsigned nbr_faces_[26] = {};  // the brick faces (Around::faces) a step crosses from a cell on them
  double half_len_[26] = {};     // half the step length (m)
  double h_scale_ = 1.0;         // lowest cell cost: keeps the heuristic admissible

  // Search state.
  bool searching_ = false;
  CellId goal_ = 0, last_start_ = 0;
  double km_ = 0.0;
  std::vector<HeapEntry> heap_;
  std::vector<CellId> dirty_;  // cells whose cost changed since the last Plan()
  std::vector<CellId> probe_;  // scratch of the isolation probe
  // The isolation probe's visited cells whose brick is not stored (unknown space never written):
  // marked here rather than through Mut, which would allocate their bricks.
  std::unordered_set<CellId> probe_unstored_;
  std::vector<CellId> touched_;  // cells whose rhs (and so g) may be finite (flag kTouched)

  bool has_home_ = false;
  Vec3 home_ = Vec3::Zero();

  // clearance_from = centre: the cells a diagonal step passes by (the other cells of the unit
  // square or cube the step spans, as indices into nbr_), which must be passable for the step
  // (StepClear); and the offsets of the box-to-box clearance ball, over which SegmentCost looks
  // for the rock a straight segment must keep the radius from.
  bool from_centre_ = false;
  int passed_[26][6] = {};
  int passed_count_[26] = {};
  std::vector<int64_t> box_ball_;
};

}  // namespace cb::planning
