#!/usr/bin/env python3
"""Writes the stress worlds (worlds/stress/) and their missions (scenarios/stress/).

Each stress world is a small closed mesh built to make one class of collision happen on purpose
(the world file's header names the class and gives the geometry in numbers). Standard library only.

Most worlds are a union of axis-aligned free-space boxes, meshed exactly: the box faces' coordinates
cut space into a rectilinear grid, a grid cell is free when it lies inside a box, and every face
between a free cell and a rock cell (or the grid's outside) becomes two triangles, facing into the
free space. Every vertex is a grid node, so neighbouring faces share their edges (no T-junctions) and
the mesh is closed. The free volume by construction is the sum of the free cells' volumes. The seam
world is two tube meshes instead (see seam_tiles).

worlds/stress/manifest.json lists, per world, that volume, the rock surface's area, the triangle
count, the start and the free boxes themselves: tests/sim/stress_worlds_test.cc reads it as its
oracle (the voxels whose centre lies in a free box are the ground truth's free space).

  scripts/gen_stress_worlds.py            # rewrites worlds/stress/ and scenarios/stress/
  scripts/gen_stress_worlds.py --check    # exits 1 if a committed file differs from what it writes
"""

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def fmt(v):
    """A coordinate as written: the shortest decimal that reads back the same, no '-0'."""
    v = round(v, 6)
    if v == 0:
        v = 0.0
    s = repr(v)
    return s[:-2] if s.endswith(".0") else s


class Mesh:
    def __init__(self):
        self.vertices = []
        self.index = {}
        self.triangles = []

    def vertex(self, p):
        key = tuple(round(c, 6) for c in p)
        if key not in self.index:
            self.index[key] = len(self.vertices)
            self.vertices.append(key)
        return self.index[key]

    def quad(self, a, b, c, d):
        """Two triangles a-b-c, a-c-d (counter-clockwise seen from the side the normal faces)."""
        ia, ib, ic, id_ = (self.vertex(p) for p in (a, b, c, d))
        self.triangles.append((ia, ib, ic))
        self.triangles.append((ia, ic, id_))

    def add(self, other):
        for t in other.triangles:
            self.triangles.append(tuple(self.vertex(other.vertices[i]) for i in t))

    def obj(self, header):
        lines = ["# " + h for h in header.splitlines()]
        lines += ["v %s %s %s" % tuple(fmt(c) for c in v) for v in self.vertices]
        lines += ["f %d %d %d" % (a + 1, b + 1, c + 1) for a, b, c in self.triangles]
        return "\n".join(lines) + "\n"

    def area(self):
        total = 0.0
        for a, b, c in self.triangles:
            pa, pb, pc = (self.vertices[i] for i in (a, b, c))
            u = [pb[i] - pa[i] for i in range(3)]
            w = [pc[i] - pa[i] for i in range(3)]
            cr = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
            total += 0.5 * sum(x * x for x in cr) ** 0.5
        return total

    def bounds(self):
        lo = [min(v[i] for v in self.vertices) for i in range(3)]
        hi = [max(v[i] for v in self.vertices) for i in range(3)]
        return lo, hi


def box_union(boxes, max_cell_m=2.0):
    """The closed mesh of a union of free boxes ((x0, y0, z0), (x1, y1, z1)), and its volume. Grid
    intervals longer than max_cell_m are split evenly, so no triangle is much larger than a tile's."""
    axes = []
    for i in range(3):
        cuts = sorted({b[s][i] for b in boxes for s in (0, 1)})
        axis = [cuts[0]]
        for a, b in zip(cuts, cuts[1:]):
            pieces = max(1, -int(-(b - a) // max_cell_m))
            axis += [a + (b - a) * p / pieces for p in range(1, pieces)] + [b]
        axes.append(axis)
    n = [len(a) - 1 for a in axes]

    def centre(i, j, k):
        return ((axes[0][i] + axes[0][i + 1]) / 2, (axes[1][j] + axes[1][j + 1]) / 2, (axes[2][k] + axes[2][k + 1]) / 2)

    def free(i, j, k):
        if not (0 <= i < n[0] and 0 <= j < n[1] and 0 <= k < n[2]):
            return False
        c = centre(i, j, k)
        return any(all(b[0][a] < c[a] < b[1][a] for a in range(3)) for b in boxes)

    mesh = Mesh()
    volume = 0.0
    for i in range(n[0]):
        for j in range(n[1]):
            for k in range(n[2]):
                if not free(i, j, k):
                    continue
                x0, x1 = axes[0][i], axes[0][i + 1]
                y0, y1 = axes[1][j], axes[1][j + 1]
                z0, z1 = axes[2][k], axes[2][k + 1]
                volume += (x1 - x0) * (y1 - y0) * (z1 - z0)
                # Each face towards rock, wound so that its normal points into this (free) cell.
                if not free(i - 1, j, k):
                    mesh.quad((x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1))
                if not free(i + 1, j, k):
                    mesh.quad((x1, y0, z0), (x1, y0, z1), (x1, y1, z1), (x1, y1, z0))
                if not free(i, j - 1, k):
                    mesh.quad((x0, y0, z0), (x0, y0, z1), (x1, y0, z1), (x1, y0, z0))
                if not free(i, j + 1, k):
                    mesh.quad((x0, y1, z0), (x1, y1, z0), (x1, y1, z1), (x0, y1, z1))
                if not free(i, j, k - 1):
                    mesh.quad((x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0))
                if not free(i, j, k + 1):
                    mesh.quad((x0, y0, z1), (x0, y1, z1), (x1, y1, z1), (x1, y0, z1))
    return mesh, volume


def tube(x0, x1, y0, y1, z0, z1, cap_at_x0, cap_at_x1, segments):
    """A rectangular tube along x, open at an end unless capped there, faces inwards. Its long faces
    are cut into `segments` pieces along x (a tile's mesh is more than one quad per wall)."""
    m = Mesh()
    xs = [x0 + (x1 - x0) * s / segments for s in range(segments + 1)]
    for a, b in zip(xs, xs[1:]):
        m.quad((a, y0, z0), (b, y0, z0), (b, y1, z0), (a, y1, z0))  # floor, normal +z
        m.quad((a, y0, z1), (a, y1, z1), (b, y1, z1), (b, y0, z1))  # ceiling, -z
        m.quad((a, y0, z0), (a, y0, z1), (b, y0, z1), (b, y0, z0))  # wall y0, +y
        m.quad((a, y1, z0), (b, y1, z0), (b, y1, z1), (a, y1, z1))  # wall y1, -y
    if cap_at_x0:
        m.quad((x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1))
    if cap_at_x1:
        m.quad((x1, y0, z0), (x1, y0, z1), (x1, y1, z1), (x1, y1, z0))
    return m


# ---------------------------------------------------------------------------------------------
# The worlds. Each returns (mesh, volume_m3, description, start, waypoints, mission overrides).
# Waypoints are where the class bites; the mission files fly them with the waypoints planner.


def boundary_tunnel():
    boxes = [((0, 0, 0), (20, 3, 3))]
    mesh, vol = box_union(boxes)
    desc = """Class: floor and ceiling lying exactly on voxel boundaries at 0.5 m and at 0.3 m.
A straight tunnel, x 0..20 m, y 0..3 m, z 0..3 m (floor z = 0, ceiling z = 3.0, walls y = 0 and
y = 3.0, ends x = 0 and x = 20: every face a multiple of both 0.5 and 0.3). A return from a face
lies on the face between two voxels, so with range noise it falls on either side, and a ray
grazing the floor carves the voxel just above it free. The route flies the tunnel low (z 0.75,
the lowest passable cell centre at both resolutions) and back high (z 2.25)."""
    way = [(18.5, 1.5, 0.75), (18.5, 1.5, 2.25), (1.5, 1.5, 2.25), (1.5, 1.5, 0.75)]
    return mesh, vol, desc, (1.5, 1.5, 1.5), way, 90, boxes


def boundary_headroom():
    boxes = [((0, 0, 0), (15, 3, 1.5))]
    mesh, vol = box_union(boxes)
    desc = """Class: floor and ceiling on voxel boundaries, at the least headroom both resolutions can
fly: 1.5 m (a multiple of 0.5 and 0.3). A straight tunnel, x 0..15 m, y 0..3 m, floor z = 0,
ceiling z = 1.5. With a 0.4 m body one layer of cells is passable at 0.5 m (z 0.5..1.0) and at
0.3 m (z 0.6..0.9): the body flies 0.35 m (0.5 m map) from rock above and below, both faces lying
on voxel boundaries, and neither surface is in the VLP-16's +-15 deg view closer than 2.8 m."""
    way = [(13.5, 1.5, 0.75), (1.5, 1.5, 0.75)]
    return mesh, vol, desc, (1.5, 1.5, 0.75), way, 60, boxes


def thin_wall():
    boxes = [
        ((0, 0, 0), (6.05, 8, 3)),
        ((6.2, 0, 0), (12, 8, 3)),
        ((6.05, 3.1, 0), (6.2, 5.1, 2.2)),  # the doorway
    ]
    mesh, vol = box_union(boxes)
    desc = """Class: a wall thinner than a voxel. A room x 0..12 m, y 0..8 m, z 0..3 m divided by a wall
0.15 m thick (x 6.05..6.20: inside one voxel at 0.5 m, x 6.0..6.5, and at 0.3 m, x 6.0..6.3) with a
doorway 2.0 m wide (y 3.1..5.1) and 2.2 m high. Rays flying along the wall on one side cross the
wall's voxel in its empty part and carve it free while the other side's returns mark it; the route
flies along the wall on both sides (x 5.25 and x 7.0, the nearest passable cells at both
resolutions) and through the doorway twice."""
    way = [(5.25, 1.0, 1.5), (5.25, 7.0, 1.5), (7.0, 4.1, 1.2), (7.0, 1.0, 1.5), (7.0, 7.0, 1.5), (3.0, 4.1, 1.5)]
    return mesh, vol, desc, (2.0, 4.0, 1.5), way, 90, boxes


def seam_tiles():
    # Two tiles as a Gazebo tile world has them: tubes open at the joining end, overlapping.
    boxes = [((0.0, -1.8, 0.1), (10.3, 1.8, 3.6)), ((10.0, -1.8, 0.1), (20.3, 1.8, 3.6))]
    a = tube(0.0, 10.3, -1.8, 1.8, 0.1, 3.6, cap_at_x0=True, cap_at_x1=False, segments=6)
    b = tube(10.0, 20.3, -1.8, 1.8, 0.1, 3.6, cap_at_x0=False, cap_at_x1=True, segments=6)
    mesh = Mesh()
    mesh.add(a)
    mesh.add(b)
    vol = 20.3 * 3.6 * 3.5
    desc = """Class: two tiles overlapping at a seam. Two tunnel tiles (tubes 3.6 m wide, y -1.8..1.8, and
3.5 m high, floor z = 0.1, ceiling z = 3.6), each closed by a cap at its far end and open at the
joining end, overlap by 0.3 m: tile A spans x 0..10.3, tile B x 10.0..20.3. In the overlap the
walls, floor and ceiling are doubled (coplanar faces) and each tile's open rim lies in the other's
faces: the mesh has open edges there (world-info lists the two rims) but the free space is closed.
The free volume counts the overlap once: 20.3 x 3.6 x 3.5 m. The route crosses the seam low (0.8 m
above the floor) and near a wall, and back."""
    way = [(18.5, 0.0, 0.9), (18.5, 1.0, 2.0), (1.5, 1.0, 2.0), (1.5, -1.0, 0.9)]
    return mesh, vol, desc, (1.5, 0.0, 1.8), way, 90, boxes


def overhang_climb():
    boxes = [
        ((0, 0, 0), (9, 3, 3)),  # lower tunnel
        ((9, 0, 0), (14, 3, 4.5)),  # climb chamber, under the ledge
        ((12, 0, 4.5), (14, 3, 5.0)),  # beside the ledge's lip
        ((9, 0, 5.0), (14, 3, 9)),  # climb chamber, over the ledge
        ((14, 0, 5.5), (23, 3, 8.5)),  # upper tunnel
    ]
    mesh, vol = box_union(boxes)
    desc = """Class: an overhang above a climb. A lower tunnel (x 0..9 m, y 0..3 m, z 0..3 m) opens into a
climb chamber (x 9..14 m, z 0..9 m) whose far wall is a 5.5 m step up to an upper tunnel (x 14..23 m,
z 5.5..8.5 m). A ledge of rock 0.5 m thick (z 4.5..5.0) sticks out 3 m from the chamber's near wall
(x 9..12) over the climb: the way up passes its lip (x 12, z 4.5..5.0) from below. From the lower
tunnel its underside lies above the VLP-16's +15 deg view; the route climbs past it into the upper
tunnel and comes back down."""
    way = [(7.0, 1.5, 1.5), (13.0, 1.5, 3.5), (13.0, 1.5, 7.0), (21.0, 1.5, 7.0), (13.0, 1.5, 7.0), (7.0, 1.5, 1.5)]
    return mesh, vol, desc, (2.0, 1.5, 1.5), way, 120, boxes


def low_passage():
    boxes = [
        ((0, 0, 0), (8, 8, 4)),  # room A
        ((8, 2.8, 0), (12, 5.3, 1.2)),  # the passage
        ((12, 0, 0), (20, 8, 4)),  # room B
    ]
    mesh, vol = box_union(boxes)
    desc = """Class: a low passage. Two rooms (x 0..8 m and 12..20 m, y 0..8 m, z 0..4 m) joined by a passage
4 m long, 2.5 m wide (y 2.8..5.3) with 1.2 m of headroom (floor z = 0, ceiling z = 1.2). A 0.8 m
body fits with 0.2 m above and below; at 0.5 m the map cannot represent that (the ceiling's voxel
z 1.0..1.5 is rock) and the passage is closed, at 0.3 m with a 0.3 m body one layer of cells
(z 0.3..0.6) is passable. The route goes through the passage into room B and back."""
    way = [(6.0, 4.0, 0.6), (14.0, 4.0, 0.6), (16.0, 4.0, 2.0), (6.0, 4.0, 0.6)]
    return mesh, vol, desc, (3.0, 4.0, 1.5), way, 90, boxes


def vertical_shaft():
    boxes = [
        ((0, 0, 0), (12, 3, 3)),  # lower tunnel
        ((9, 0, 3), (12, 3, 13)),  # the shaft
        ((9, 0, 13), (21, 3, 16)),  # upper tunnel
    ]
    mesh, vol = box_union(boxes)
    desc = """Class: a vertical shaft. A lower tunnel (x 0..12 m, y 0..3 m, z 0..3 m) and an upper tunnel
(x 9..21 m, z 13..16 m) joined by a shaft 3 m square (x 9..12, y 0..3) and 10 m tall (z 3..13). In
the shaft the VLP-16 (+-15 deg) sees the walls only about 1 m above and below itself: the climb and
the descent move into space it has not seen, and the upper tunnel's ceiling over the shaft comes
into view only from below. The route climbs the shaft, flies into the upper tunnel and comes back."""
    way = [(10.5, 1.5, 1.5), (10.5, 1.5, 14.5), (19.0, 1.5, 14.5), (10.5, 1.5, 14.5), (10.5, 1.5, 1.5)]
    return mesh, vol, desc, (2.0, 1.5, 1.5), way, 120, boxes


def wide_hall():
    boxes = [((0, 0, 0.05), (30, 30, 8.05))]
    mesh, vol = box_union(boxes)
    desc = """Class: a flat floor under a wide void. A hall 30 x 30 m and 8 m high (floor z = 0.05, just above
a voxel boundary at both 0.5 and 0.3 m, ceiling z = 8.05). Flying 1-2 m above the floor the
VLP-16 (+-15 deg) sees the floor only from 3.7-7.5 m away, by rays grazing it at 15 deg or less,
and the walls are up to 30 m away. The route crosses the hall at 1.2 m and 2.0 m above the floor."""
    way = [(27.0, 3.0, 1.25), (27.0, 27.0, 2.05), (3.0, 27.0, 1.25), (15.0, 15.0, 1.25), (3.0, 3.0, 2.05)]
    return mesh, vol, desc, (3.0, 3.0, 2.05), way, 110, boxes


WORLDS = {
    "boundary_tunnel": boundary_tunnel,
    "boundary_headroom": boundary_headroom,
    "thin_wall": thin_wall,
    "seam_tiles": seam_tiles,
    "overhang_climb": overhang_climb,
    "low_passage": low_passage,
    "vertical_shaft": vertical_shaft,
    "wide_hall": wide_hall,
}


def outputs():
    files = {}
    manifest = {}
    for name, make in WORLDS.items():
        mesh, vol, desc, start, way, duration, boxes = make()
        lo, hi = mesh.bounds()
        area = mesh.area()
        header = desc + "\nGenerated by scripts/gen_stress_worlds.py; do not edit by hand."
        files["worlds/stress/%s.obj" % name] = mesh.obj(header)
        pad = 1.0
        bmin = ", ".join(fmt(c - pad) for c in lo)
        bmax = ", ".join(fmt(c + pad) for c in hi)
        world = ["# " + h for h in header.splitlines()]
        world += [
            "# Free volume by construction %s m3; rock surface %s m2; %d triangles."
            % (fmt(round(vol, 3)), fmt(round(area, 3)), len(mesh.triangles)),
            "name: %s" % name,
            "meshes:",
            "  - {file: %s.obj, scale: 1, up_axis: z}" % name,
            "start: {x: %s, y: %s, z: %s, yaw: 0}" % tuple(fmt(c) for c in start),
            "bounds: {min: [%s], max: [%s]}" % (bmin, bmax),
        ]
        files["worlds/stress/%s.yaml" % name] = "\n".join(world) + "\n"
        waypoints = ", ".join("[%s]" % ", ".join(fmt(c) for c in w) for w in way)
        scenario = [
            "# The waypoints planner on the stress world %s (worlds/stress/%s.yaml: its header says which" % (name, name),
            "# collision class it provokes), with 3 cm range noise, counting every contact instead of ending",
            "# at the first. The waypoints are where the class bites. tests/sim/stress_worlds_test.cc flies",
            "# it and asserts no contact; --set map.resolution_m=0.3 flies it on the finer map.",
            "world: ../../worlds/stress/%s.yaml" % name,
            "seed: 1",
            "mission: {duration_s: %d, checkpoints_s: [%d], return_home: false, stop_on_collision: false}"
            % (duration, duration),
            "vehicle: {max_speed_mps: 1.5, radius_m: 0.4}",
            "sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}",
            "map: {resolution_m: 0.5, insert_range_m: 10}",
            "# The planning window covers the world from the start, so a waypoint beyond the map's",
            "# reach is planned towards (through unknown space, cut where the known space ends) rather",
            "# than given up as outside the window.",
            "path_planner: {initial_window_min_m: [%s], initial_window_max_m: [%s]}" % (bmin, bmax),
            "planner:",
            "  name: waypoints",
            "  waypoints: [%s]" % waypoints,
            "controller: {name: nmpc}",
        ]
        files["scenarios/stress/%s.yaml" % name] = "\n".join(scenario) + "\n"
        manifest[name] = {
            "volume_m3": round(vol, 6),
            "area_m2": round(area, 6),
            "triangles": len(mesh.triangles),
            "start": list(start),
            "free_boxes": [[list(b[0]), list(b[1])] for b in boxes],
        }
    files["worlds/stress/manifest.json"] = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    return files


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files, write nothing")
    args = ap.parse_args()
    stale = []
    for rel, text in outputs().items():
        path = ROOT / rel
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(rel)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    if stale:
        print("out of date (run scripts/gen_stress_worlds.py):", " ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
