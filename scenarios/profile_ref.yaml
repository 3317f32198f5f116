# The speed benchmark: one 1200 s REF mission (ref-paper) at 0.5 m on the larger generated cave,
# with the per-stage profile and the raycast-only bound:
#   cavebench run scenarios/profile_ref.yaml --out results/profile --profile
# Peak memory at 0.3 m: add --set map.resolution_m=0.3. The world is the larger cave because the
# faithful ref-paper preset finishes worlds/paper_cave.yaml (no candidate frontier left) and flies
# home within the first two minutes; in this cave it flies the whole 1200 s.
world: worlds/paper_cave_large.yaml
seed: 1
mission: {duration_s: 1200, checkpoints_s: [100, 300, 600, 900, 1200], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
