# The fidelity audit's measurement runs (docs/fidelity.md): the paper-table settings
# (scenarios/paper_table.yaml: the paper cave, 1200 s, 1.5 m/s, 0.5 m voxels, 10 m insertion range,
# no homing, range noise 0.03 m, so that two seeds are two different flights for every planner,
# REF included) without its sweep. Each arm of the audit is this file plus one or more --set overrides:
#   cavebench run scenarios/fidelity.yaml --set seed=1 --set planner.name=ref-paper \
#     --set planner.ref.seen_in_fov=true --out runs/fov-s1 --quiet
world: worlds/paper_cave.yaml
seed: 1
mission: {duration_s: 1200, checkpoints_s: [100, 300, 600, 900, 1200], return_home: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
