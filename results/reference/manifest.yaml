# The regression reference set (scripts/regress.py): short, fast missions whose summaries and
# curves are committed beside this file (one directory per run: summary.json, timeseries.csv).
# Regenerate after an intended behaviour change with
#   scripts/regress.py update --binary build/cavebench
# and commit the result with the change that caused it. Add a run by adding an entry (REF and the
# baselines belong here once they land: planner.name=ref-paper etc.).
#
# Each entry: name (its directory), scenario (relative to the repository root), set (the --set
# overrides of `cavebench run`).
runs:
  - name: waypoints-nmpc-s1
    scenario: scenarios/smoke.yaml
    set: [controller.name=nmpc, seed=1]
  - name: waypoints-pd-s1
    scenario: scenarios/smoke.yaml
    set: [controller.name=pd, seed=1]
  - name: waypoints-nmpc-noise-s1
    scenario: scenarios/smoke.yaml
    set: [controller.name=nmpc, sensor.noise_std_m=0.03, seed=1]
  - name: waypoints-nmpc-noise-s2
    scenario: scenarios/smoke.yaml
    set: [controller.name=nmpc, sensor.noise_std_m=0.03, seed=2]
  - name: ref-paper-s1
    scenario: scenarios/smoke_ref.yaml
    set: [mission.duration_s=30, "mission.checkpoints_s=[10, 30]"]
  - name: ref-code-s1
    scenario: scenarios/smoke_ref.yaml
    set: [planner.name=ref-code, mission.duration_s=30, "mission.checkpoints_s=[10, 30]"]
  - name: mbplanner-s1
    scenario: scenarios/smoke_ref.yaml
    set: [planner.name=mbplanner, mission.duration_s=30, "mission.checkpoints_s=[10, 30]"]
  - name: nearest-frontier-s1
    scenario: scenarios/smoke_ref.yaml
    set: [planner.name=nearest-frontier, mission.duration_s=30, "mission.checkpoints_s=[10, 30]"]

# Per-metric tolerances of summary.json fields: equal (must match exactly), rel (|new - ref| <=
# rel * |ref|, with an absolute floor `min` for values near zero), abs (|new - ref| <= abs).
# The binary is deterministic for a scenario and seed, so on the same build every run matches
# exactly; the tolerances say how much drift an unrelated change (compiler, a refactor that
# reorders floating-point sums, a library update) may cause before it counts as a regression.
tolerances:
  status:
    equal: true
    why: a mission that completed must still complete; a new collision or stuck ending is a regression
  completed: {equal: true, why: same as status}
  homed: {equal: true, why: return-home is part of the mission}
  collisions:
    equal: true
    why: a count of safety failures; a single new collision is a regression, never noise
  explored_volume_m3:
    rel: 0.05
    min: 5.0
    why: >-
      the headline metric; floating-point drift moves the path by centimetres and the explored
      volume by well under 1 %, while a changed planner, map or sensor moves it by more than 5 %
  distance_m:
    rel: 0.05
    min: 1.0
    why: path length; controller or planning changes show here first, drift stays under 1 %
  coverage:
    abs: 0.03
    why: a fraction of the reachable free volume; 3 points is about 30 m3 on the small cave, the 5 % volume band
  min_clearance_m:
    abs: 0.2
    why: safety margin to the walls; 0.2 m is half the vehicle radius
  duration_s:
    rel: 0.10
    min: 1.0
    why: when the mission ends (completion or time limit); a slower controller or a planner stall shows here

# Checkpoints (summary.json checkpoints, matched by t_s): `reached` must be equal, and these
# fields use the tolerances above.
checkpoint_fields: [explored_volume_m3, distance_m, coverage]

# Curves (timeseries.csv, compared second by second over the common time span): the largest
# deviation must stay under rel_of_final times the reference's final value (a band relative to the
# final value, so the first seconds, with tiny values, are not held to a relative band).
curves:
  explored_volume_m3:
    rel_of_final: 0.05
    why: the whole exploration curve, not only its end, must stay in the 5 % band
  distance_m:
    rel_of_final: 0.05
    why: same as distance_m
