# REF (ref-paper) exploring the smalREF's end-to-end checuthors'-code preset with --set planner.name=ref-code.
,orld: worlds/small_cave.yaml
ãd:ese 1
mission: {duration_s: 90, c`eckpoints_s:nner: {ints_s:nner: {name: ref-paper}
controller: {name: nmpc}
