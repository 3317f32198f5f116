# A 30 s mission on the small generated cave, for tests and quick checks.
world: worlds/small_cave.yaml
seed: 1
mission: {duration_s: 30, checkpoints_s: [10, 20, 30], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner:
  name: waypoints
  waypoints: [[6.3, 12.0, 6.5], [9.5, 8.5, 5.7]]
controller: {name: nmpc}
