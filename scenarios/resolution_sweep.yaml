# The paper's voxel-resolution experiment (REF paper, Sec. V, figures "400 second exploration
# mission ... with voxel resolution 0.3, 0.5 and 0.7 m", and one 900 s mission at 0.9 m): REF on
# the paper-scale cave at 1.5 m/s, 400 s missions at 0.3, 0.5, 0.7 and 0.9 m, plus the 900 s one.
#   cavebench sweep scenarios/resolution_sweep.yaml -j 2 && cavebench table results/sweeps/resolution_sweep
world: worlds/paper_cave.yaml
seed: 1
mission: {duration_s: 400, checkpoints_s: [100, 200, 300, 400], return_home: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
sweep:
  map.resolution_m: [0.3, 0.5, 0.7, 0.9]
  cells:
    - {map.resolution_m: 0.9, mission.duration_s: 900, mission.checkpoints_s: [100, 300, 600, 900]}
