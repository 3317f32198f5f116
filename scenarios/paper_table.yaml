# The paper's comparison (REF paper, Table: explored volume and distance at 100, 300, 600, 900 and
# 1200 s): REF (ref-paper, and the public code's ref-code) against the mbplanner-style baseline and
# the frontier baselines in the paper's own cave (worlds/ltu_cave.yaml, imported from the LTU
# Gazebo world the paper flew in), 1200 s missions, five seeds each. The same table on the larger
# generated cave: scenarios/paper_table_generated.yaml.
#   cavebench sweep scenarios/paper_table.yaml -j 2 && cavebench table results/sweeps/paper_table
# The paper ran both planners at similar velocity (1.5 m/s) and voxel resolution, and its table's
# missions do not return to base (Sec. V: "the MAVs do not return to base in considered cases"):
# return_home is false here, so no mission stops exploring early to fly home.
# Range noise is on at the VLP-16's +-3 cm (sensor.noise_std_m 0.03): the seed drives the sensor's
# noise stream, so each seed maps a different cloud and every planner, deterministic ones (REF, the
# frontier baselines) included, flies a different flight per seed. Without noise a deterministic
# planner would fly one flight five times.
world: worlds/ltu_cave.yaml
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
