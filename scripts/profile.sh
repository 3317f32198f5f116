#!/usr/bin/env bash
# The speed benchmark, the plain loop against the pipelined one in the same run: the 1200 s
# REF mission of scenarios/profile_ref.yaml with `--profile`, first with the serial loop
# (timing.map_pipeline=false), then with the map update beside the flight (timing.map_pipeline=true,
# the default). Each prints its per-stage profile, real-time factor, raycast-only
# bound and peak memory; a closing table sets the runs side by side.
#
# Usage: scripts/profile.sh [OUT_DIR] [--repeat N] [--binary PATH]... [--pipeline-only] [--set KEY=VALUE ...]
#   --repeat N       N rounds (1 by default). The host's speed drifts from minute to minute (the
#                    raycast-only bound of one build moves with it on a shared machine), so one run
#                    says little; the closing table gives each group's median.
#   --binary PATH    the cavebench binary (build/cavebench by default). Given more than once, the
#                    binaries take turns within each round, so host drift falls on all of them
#                    alike: an A/B comparison of two builds. The table also says whether every run
#                    of a group flew the same flight (end status, explored volume, distance).
#   --pipeline-only  only the pipelined loop (the default mode; the serial loop takes longer).
#   --set ...        passed to `cavebench run` (e.g. --set map.resolution_m=0.3).
# Compare builds by their median share of the bound (the run's factor over the raycast-only bound
# measured in the same run) as much as by the factor itself: it moves less with the host.
# Needs a Release build in build/ (scripts/build.sh). One round of both modes flies two 1200 s
# missions: minutes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/results/profile"
if [[ $# -gt 0 && $1 != --* ]]; then
  out=$1
  shift
fi
repeat=1
binaries=()
modes=(false true)
pass=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --repeat)
      [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || { echo "profile.sh: --repeat needs a positive integer" >&2; exit 2; }
      repeat=$2
      shift 2
      ;;
    --binary)
      [[ $# -ge 2 ]] || { echo "profile.sh: --binary needs a path" >&2; exit 2; }
      binaries+=("$2")
      shift 2
      ;;
    --pipeline-only)
      modes=(true)
      shift
      ;;
    *)
      pass+=("$1")
      shift
      ;;
  esac
done
[[ ${#binaries[@]} -gt 0 ]] || binaries=("$root/build/cavebench")
for b in "${binaries[@]}"; do
  if [[ ! -x "$b" ]]; then
    echo "profile.sh: no cavebench binary at $b (run scripts/build.sh first)" >&2
    exit 2
  fi
done
mkdir -p "$out"
runs="$out/runs.tsv"
printf 'binary\tpath\tmap_pipeline\tround\twall_s\trtf\tbound_rtf\tshare_pct\twait_s\tflight\n' > "$runs.tmp"
single=$([[ $repeat -eq 1 && ${#binaries[@]} -eq 1 ]] && echo 1 || echo 0)
for ((round = 1; round <= repeat; ++round)); do
  for pipe in "${modes[@]}"; do
    for j in "${!binaries[@]}"; do
      name="map_pipeline_$pipe"
      [[ $single -eq 1 ]] || name="b$((j + 1))_${name}_r$round"
      log="$out/$name.txt"
      echo "== ${binaries[$j]}: timing.map_pipeline=$pipe, round $round of $repeat"
      "${binaries[$j]}" run "$root/scenarios/profile_ref.yaml" --quiet --profile --out "$out/$name" \
        --set "timing.map_pipeline=$pipe" ${pass[@]+"${pass[@]}"} | tee "$log"
      wall=$(sed -n 's/^profile: .* in \([0-9.]*\) wall s, real-time factor \([0-9.]*\)$/\1/p' "$log")
      rtf=$(sed -n 's/^profile: .*real-time factor \([0-9.]*\)$/\1/p' "$log")
      bound=$(sed -n 's/.*raycast-only bound: .*real-time factor \([0-9.]*\) (this run.*/\1/p' "$log")
      share=$(sed -n 's/.*(this run reached \([0-9]*\) % of it).*/\1/p' "$log")
      wait=$(sed -n 's/.*the main thread waited \([0-9.]*\) s.*/\1/p' "$log")
      # The run's last line: "<dir>: <status> (...) after T s: explored V m3, distance D m, ...".
      flight=$(sed -n 's/^[^ ]*: \([a-z_]*\) .* after \([0-9.]*\) s: explored \([0-9.]*\) m3, distance \([0-9.]*\) m.*/\1 at \2 s, \3 m3, \4 m/p' "$log" | tail -n 1)
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$((j + 1))" "${binaries[$j]}" "$pipe" "$round" \
        "${wall:-}" "${rtf:-}" "${bound:-}" "${share:-}" "${wait:-n/a}" "${flight:-}" >> "$runs.tmp"
    done
  done
done
mv "$runs.tmp" "$runs"
/usr/bin/python3 - "$runs" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
groups = {}
for r in rows:
    groups.setdefault((r["binary"], r["path"], r["map_pipeline"]), []).append(r)
print("profile.sh: %d run(s); per build and loop, the median and range of the real-time factor and "
      "the median share of the raycast-only bound (runs in %s)" % (len(rows), sys.argv[1]))
flights = {}  # map_pipeline -> {build: its runs' flights}
for (b, path, pipe), rs in groups.items():
    rtf = [float(r["rtf"]) for r in rs if r["rtf"]]
    share = [float(r["share_pct"]) for r in rs if r["share_pct"]]
    loop = "map pipeline" if pipe == "true" else "serial loop"
    if not rtf:
        print("  build %s (%s), %s: no profile line in its log" % (b, path, loop))
        continue
    own = {r["flight"] for r in rs}
    flights.setdefault(pipe, {})[b] = own
    same = len(own) == 1
    print("  build %s (%s), %s: %d run(s), real-time factor median %.1f (%.1f-%.1f), median share %.0f %%; %s" %
          (b, path, loop, len(rtf), statistics.median(rtf), min(rtf), max(rtf),
           statistics.median(share) if share else float("nan"),
           ("the same flight in every run: " + rs[0]["flight"]) if same else "FLIGHTS DIFFER between runs"))
for pipe, by_build in flights.items():
    union = set().union(*by_build.values())
    if len(by_build) > 1 and len(union) > 1:
        print("  map_pipeline=%s: the builds flew different flights: %s" % (pipe, "; ".join(sorted(union))))
PY
