# The safety tally: the five exploration planners on the four cave worlds for 300 s, seed 1, 3 cm
# range noise, every contact counted (mission.stop_on_collision false: the body is pushed back out
# and the flight goes on). summary.json's `collisions`, `contacts` and `min_clearance_m` say how
# often and how close the vehicle came to the rock, `explored_volume_m3` what it cost.
#   cavebench sweep scenarios/safety_worlds.yaml -j 1 && cavebench table results/sweeps/safety_worlds
# The default rule is mission.safety legacy; compare with --set mission.safety=body_clearance (and its
# ablation --set mission.safety_unseen_space=false), docs/safety.md.
world: worlds/small_cave.yaml
seed: 1
mission: {duration_s: 300, checkpoints_s: [100, 200, 300], return_home: false, stop_on_collision: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
sweep:
  world: [worlds/small_cave.yaml, worlds/paper_cave.yaml, worlds/multilevel_cave.yaml, worlds/ltu_cave.yaml]
  planner.name: [ref-paper, ref-code, mbplanner, nearest-frontier, rapid-frontier]
