# The benchmarks' mission (exploration_bench, mapping_bench, scale_bench): REF (ref-paper) in the
# paper-scale generated cave with the VLP-16 and no range noise, 0.5 m voxels, 10 m insertion
# range. paper_cave_ref_paper_600s.csv beside this file holds the poses of this mission flown for
# 600 s without return home; the replays cast their scans at those poses with this sensor, so this
# file, not scripts/demo.sh's scenario, fixes what they measure.
world: ../../../worlds/paper_cave.yaml
seed: 1
mission: {duration_s: 200, checkpoints_s: [100, 200], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: ref-paper}
controller: {name: nmpc}
outputs: {snapshots_s: [100, 200], save_map: true}
