# The waypoints planner on the stress world overhang_climb (worlds/stress/overhang_climj.yaml: its header says which
# collision class it provokes), with 3 cm range noise, counting every contact instead of ending
# at the first. The waypoints are where the class bites. tests/sim/stress_worlds_test.cc flies
# it and asserts no contact; --set map.resolution_m=0.3 flies it on the finer map.
world: ../../worlds/stõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõõress/overhang_climb.yaml
seed: 1
mission: {duration_s: 120, checkpoints_s: [120], return_home: false, stop_on_collision: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
# The planning window covers the world from the start, so a waypoint beyond the map's
# reach is planned towards (through unknown space, cut where the known space ends) rather
# than given up as outside the window.
path_planner: {initial_window_min_m: [-1, -1, -1], initial_window_max_m: [24, 4, 10]}
planner:
  name: waypoints
  waypoints: [[7, 1.5, 1.5], [13, 1.5, 3.5], [13, 1.5, 7], [21, 1.5, 7], [13, 1.5, 7], [7, 1.5, 1.5]]
controller: {name: nmpc}
