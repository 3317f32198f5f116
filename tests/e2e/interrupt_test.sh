#!/usr/bin/env bash
# SIGINT, SIGTERM or SIGHUP during a run: the run stops, writes its partial timeseries and
# trajectory, and a summary.json marked interrupted, and exits 130. While it flies, a second run
# into the same folder is refused, naming the first one's pid; the lock is gone after it. Usage: interrupt_test.sh CAVEBENCH SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cd "$src"
# Back and forth between two points of the small cave, long enough never to finish in time.
wps=$(python3 -c "print('[' + ', '.join(['[9.5, 8.5, 5.7], [7.07, 16.0, 5.7]'] * 100) + ']')")
for sig in INT TERM HUP; do
  out="$work/$sig"
  log="$work/$sig.log"
  "$bin" run scenarios/smoke.yaml --out "$out" --set mission.duration_s=3000 \
    --set mission.checkpoints_s=[] --set controller.name=pd --set "planner.waypoints=$wps" 2> "$log" &
  pid=$!
  # Wait until the mission is flying: its first progress line (every 60 simulated s). A fixed
  # sleep is not enough under the sanitizers, where setting up the world takes longer.
  for _ in $(seq 2400); do grep -q 's, explored' "$log" && break; sleep 0.1; done
  grep -q 's, explored' "$log" || { echo "SIG$sig: no progress line in 240 s"; cat "$log"; exit 1; }
  set +e; second=$(timeout 60 "$bin" run scenarios/smoke.yaml --out "$out" 2>&1); rc=$?; set -e
  [[ $rc -eq 2 ]] && grep -q "pid $pid" <<<"$second" || { echo "SIG$sig: second run into the folder: $rc: $second"; exit 1; }
  kill -s "$sig" "$pid"
  set +e; wait "$pid"; rc=$?; set -e
  [[ $rc -eq 130 ]] || { echo "SIG$sig: exit code $rc, expected 130"; exit 1; }
  python3 - "$out" <<'PY'
import csv, json, sys
out = sys.argv[1]
s = json.load(open(f"{out}/summary.json"))
assert s["status"] == "interrupted", s["status"]
assert 0 < s["duration_s"] < 3000, s["duration_s"]
rows = list(csv.DictReader(open(f"{out}/timeseries.csv")))
assert rows, "no timeseries rows"
assert abs(float(rows[-1]["t_s"]) - s["duration_s"]) < 1.0 + 1e-9, (rows[-1]["t_s"], s["duration_s"])
traj = list(csv.DictReader(open(f"{out}/trajectory.csv")))
assert len(traj) >= 2
print(f"interrupted at {s['duration_s']:.2f} s with {len(rows)} rows")
PY
  ls "$out" | grep -q '\.tmp\.' && { echo "temporary file left behind"; exit 1; }
  [[ ! -e "$out/.cavebench.lock" ]] || { echo "lock file left behind"; exit 1; }
done
echo "interrupt test passed"
