# The paper's comparison (scenarios/paper_table.yaml: 1200 s missions at 1.5 m/s, 0.5 m voxels, 10 m
# insertion range, the VLP-16 with +-3 cm range noise, five seeds per planner, no return home) on
# the larger generated cave worlds/paper_cave_large.yaml (`cavebench worldgen --preset
# paper-large`). worlds/paper_cave.yaml is used up before 1200 s and has voids taller than the
# VLP-16 maps from a mid-height flight; this cave's galleries are 3.4-4.2 m tall, and it is sized so
# that a 1200 s mission does not run out of cave.
#   cavebench sweep scenarios/paper_table_generated.yaml -j 2 && cavebench table results/sweeps/paper_table_generated
world: worlds/paper_cave_large.yaml
seed: 1
mission: {duration_s: 1200, checkpoints_s: [100, 300, 600, 900, 1200], return_home: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
sweep:
  planner.name: [ref-paper, mbplanner, ref-code, nearest-frontier, rapid-frontier]
  seed: [1, 2, 3, 4, 5]
