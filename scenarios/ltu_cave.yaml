# The REF paper's own cave (worlds/ltu_cave.yaml, imported from the LTU Gazebo world) with the
# smoke settings of smoke_ref.yaml: REF (ref-paper) for 120 s. Other planners:
# --set planner.name=ref-code | mbplanner | nearest-frontier | rapid-frontier.
world: worlds/ltu_cave.yaml
seed: 1
mission: {duration_s: 120, checkpoints_s: [30, 60, 90, 120], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
