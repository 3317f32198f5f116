# REF (ref-paper) exploring the small generated cave for 90 s: REF's end-to-end check.
# Run the authors'-code preset with --set planner.name=ref-code.
world: worlds/small_cave.yaml
seed: 1
mission: {duration_s: 90, checkpoints_s: [30, 60, 90], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
