# Collision check: the five exploration planners on the small generated cave for 90 s, with range
# noise on, three seeds each, plus one run of each without noise. Every cell should end with
# collisions = 0; min_clearance_m in each summary.json tells how close the vehicle came (the
# collision radius is vehicle.radius_m).
#   cavebench sweep scenarios/safety_sweep.yaml -j 2 && cavebench table results/sweeps/safety_sweep
# Compare loops with --set timing.map_pipeline=false (the serial loop), and D*+'s unseen floors and
# ceilings with --set path_planner.unseen_surfaces=false. Grazes are rare, so a comparison needs more
# seeds than the three here (edit the seed axis).
# The four cave worlds at 300 s, and the body-clearance rule against legacy: scenarios/safety_worlds.yaml.
world: worlds/small_cave.yaml
seed: 1
mission: {duration_s: 90, checkpoints_s: [30, 60, 90], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.02}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
sweep:
  planner.name: [ref-paper, ref-code, mbplanner, nearest-frontier, rapid-frontier]
  seed: [1, 2, 3]
  cells:
    - {planner.name: ref-paper, sensor.noise_std_m: 0.0}
    - {planner.name: ref-code, sensor.noise_std_m: 0.0}
    - {planner.name: mbplanner, sensor.noise_std_m: 0.0}
    - {planner.name: nearest-frontier, sensor.noise_std_m: 0.0}
    - {planner.name: rapid-frontier, sensor.noise_std_m: 0.0}
