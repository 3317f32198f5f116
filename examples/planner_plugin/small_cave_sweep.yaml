# closest-frontier beside REF (ref-paper) on the small generated cave, two seeds each, 60 s, with
# range noise on (without it both planners fly the same flight for every seed):
#   cavebench sweep examples/planner_plugin/small_cave_sweep.yaml -j 2 --out results/sweeps/closest_frontier
#   cavebench table results/sweeps/closest_frontier
# The planner.plugin block is read by the plugin cells only.
world: ../../worlds/small_cave.yaml
seed: 1
mission: {duration_s: 60, checkpoints_s: [20, 40, 60], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.02}
map: {resolution_m: 0.5, insert_range_m: 10}
planner:
  name: plugin
  plugin:
    path: ../../build-plugin/libclosest_frontier.so
    options: {tie_tolerance_m: 1.0, gain_radius_m: 1.5}
controller: {name: nmpc}
sweep:
  planner.name: [ref-paper, plugin]
  seed: [1, 2]
