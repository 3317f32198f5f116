# The bundled default of scripts/demo.sh: REF (ref-paper) against the mbplanner-style baseline on the
# paper-scale generated cave, as the paper's comparison, reduced to 200 s missions (the paper's
# table goes to 1200 s: scenarios/paper_table.yaml) so the two cells finish in minutes on two cores.
world: worlds/paper_cave.yaml
seed: 1
mission: {duration_s: 200, checkpoints_s: [100, 200], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
outputs: {snapshots_s: [100, 200], save_map: true}
sweep:
  planner.name: [ref-paper, mbplanner]
