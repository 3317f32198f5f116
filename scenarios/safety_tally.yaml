# The collision-free tally (docs/safety.md): the five exploration planners on the four cave worlds,
# ten seeds each, 600 s, 3 cm range noise, every contact counted (mission.stop_on_collision false:
# the body is pushed back out along the surface normal and the flight goes on). 200 runs.
#   cavebench sweep scenarios/safety_tally.yaml -j 2 && cavebench table results/sweeps/safety_tally
# Each run's summary.json gives `contacts` (time, place, surface, the map around it), `collisions`
# (contact steps) and `min_clearance_m`; `explored_volume_m3` says what the safety cost. The stress
# worlds' routes are flown by scenarios/stress/ and tests/sim/stress_worlds_test.cc.
world: worlds/small_cave.yaml
seed: 1
mission: {duration_s: 600, checkpoints_s: [100, 300, 600], return_home: false, stop_on_collision: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
sweep:
  world: [worlds/small_cave.yaml, worlds/paper_cave.yaml, worlds/multilevel_cave.yaml, worlds/ltu_cave.yaml]
  planner.name: [ref-paper, ref-code, mbplanner, nearest-frontier, rapid-frontier]
  seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
