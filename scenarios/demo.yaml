# The bundled default of scripts/demo.sh: REF (ref-paper) on the paper-scale generated cave, a
# reduced 300 s mission (the paper's table goes to 1200 s) that runs in well under a minute.
world: worlds/paper_cave.yaml
seed: 1
mission: {duration_s: 300, checkpoints_s: [100, 300], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
