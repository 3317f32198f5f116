# The bundled default of scripts/demo.sh: REF (ref-paper) against the mbplanner-style baseline in
# the REF paper's own cave (worlds/ltu_cave.yaml, imported from the LTU Gazebo world), as the
# paper's comparison with the settings of scenarios/paper_table.yaml (1.5 m/s, 0.5 m voxels, the
# VLP-16 with its +-3 cm range noise, no return to base), reduced to the table's first two
# checkpoints (100 and 300 s) so the two cells finish in minutes on two cores. `cavebench table`
# sets REF's ratio to mbplanner beside the paper's at both checkpoints.
world: worlds/ltu_cave.yaml
seed: 1
mission: {duration_s: 300, checkpoints_s: [100, 300], return_home: false}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.03}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
outputs: {snapshots_s: [100, 300], save_map: true}
sweep:
  planner.name: [ref-paper, mbplanner]
