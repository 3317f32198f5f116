# The example plugin planner (closest-frontier) exploring the small generated cave for 60 s.
# Build the plugin first (docs/own-planner.md), into build-plugin/ at the top of the checkout:
#   cavebench run examples/planner_plugin/small_cave.yaml --out results/runs/closest_frontier
# Relative paths here are taken from this file's directory.
world: ../../worlds/small_cave.yaml
seed: 1
mission: {duration_s: 60, checkpoints_s: [20, 40, 60], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner:
  name: plugin
  plugin:
    path: ../../build-plugin/libclosest_frontier.so
    options: {tie_tolerance_m: 1.0, gain_radius_m: 1.5}
controller: {name: nmpc}
