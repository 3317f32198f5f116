#!/usr/bin/env bash
# The Slurm round trip: installs slurm-wlm and munge (scripts/setup.sh --with-slurm),
# starts munged, slurmctld and slurmd on this one machine (scripts/slurm/slurm.conf.in), runs a
# four-cell sweep of 5 s missions as an array job with `sbatch --wait`, collects it, and checks that
# results.csv equals the same sweep run locally (minus the wall-clock columns). The daemons it
# started are stopped on exit. Usage: slurm_roundtrip_test.sh CAVEBENCH WORKDIR
set -uo pipefail

exe=$(readlink -f "${1:?usage: $0 CAVEBENCH WORKDIR}")
work=${2:?usage: $0 CAVEBENCH WORKDIR}
src=${CAVEBENCH_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}

fail() {
  echo "slurm_roundtrip: FAIL: $*" >&2
  for f in "$work"/cluster/*.log; do
    [[ -f $f ]] && { echo "--- tail of $f" >&2; tail -n 15 "$f" >&2; }
  done
  exit 1
}

echo "slurm_roundtrip: installing slurm-wlm and munge if missing"
"$src/scripts/setup.sh" --with-slurm || fail "scripts/setup.sh --with-slurm failed (needs root or sudo and the Debian archive)"
for b in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$b" >/dev/null || fail "$b not found after installing slurm-wlm and munge"
done
[[ $(id -u) -eq 0 ]] || fail "needs root: slurmd runs jobs as root here (SlurmUser=root)"

rm -rf "$work"
mkdir -p "$work/cluster/munge" "$work/cluster/state" "$work/cluster/spool"
work=$(readlink -f "$work")
cluster=$work/cluster
chmod 711 "$cluster/munge"

# ---- The sweep: two seeds × two noise levels, 5 s missions on the small cave.
cat >"$work/sweep.yaml" <<EOF
world: $src/worlds/small_cave.yaml
seed: 1
mission: {duration_s: 5, checkpoints_s: [2, 5], return_home: false}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner: {name: waypoints, waypoints: [[8.6, 11.3, 5.7], [9.5, 8.5, 5.7]]}
controller: {name: pd}
sweep: {seed: [1, 2], sensor.noise_std_m: [0.0, 0.02]}
EOF

echo "slurm_roundtrip: local sweep (the oracle)"
"$exe" sweep "$work/sweep.yaml" --out "$work/local" -j 2 --quiet || fail "local sweep failed"

"$exe" sweep "$work/sweep.yaml" --plan --out "$work/slurm" >"$work/plan.txt" || fail "sweep --plan failed"
cat "$work/plan.txt"
ncells=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['cells']))" "$work/slurm/plan.json")
[[ $ncells -eq 4 ]] || fail "expected 4 cells in the plan, got $ncells"

# ---- The cluster.
pids=()
cleanup() {
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill "${pids[i]}" 2>/dev/null
  done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null
  done
}
trap cleanup EXIT

host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {m = int($2 / 1024 / 2); if (m > 4000) m = 4000; print m}' /proc/meminfo)
port=$((17000 + RANDOM % 2000))
sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" -e "s|@MEM@|$mem|g" -e "s|@DIR@|$cluster|g" \
    -e "s|@CTLD_PORT@|$port|g" -e "s|@SLURMD_PORT@|$((port + 1))|g" \
    "$src/scripts/slurm/slurm.conf.in" >"$cluster/slurm.conf"
export SLURM_CONF=$cluster/slurm.conf

dd if=/dev/urandom of="$cluster/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$cluster/munge/munge.key"
munged -F --force --key-file="$cluster/munge/munge.key" --socket="$cluster/munge/munge.socket" \
  --pid-file="$cluster/munge/munged.pid" --log-file="$cluster/munged.log" \
  --seed-file="$cluster/munge/munge.seed" >"$cluster/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $cluster/munge/munge.socket ]] && break; sleep 0.1; done
[[ -S $cluster/munge/munge.socket ]] || fail "munged did not start"
munge -S "$cluster/munge/munge.socket" -n | unmunge -S "$cluster/munge/munge.socket" >/dev/null \
  || fail "munge credential round trip failed"

slurmctld -D -f "$SLURM_CONF" >"$cluster/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$cluster/slurmd.out" 2>&1 &
pids+=($!)

echo "slurm_roundtrip: waiting for node $host (CPUs=$cpus, RealMemory=$mem) to come up"
up=0
for _ in $(seq 60); do
  for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null || fail "a daemon exited at start (pid $p): see the logs below"; done
  state=$(sinfo -h -N -n "$host" -o %t 2>/dev/null | head -n 1)
  if [[ $state == idle* || $state == mix* ]]; then up=1; break; fi
  sleep 0.5
done
[[ $up -eq 1 ]] || fail "node $host not idle after 30 s (state '${state:-none}')"
sinfo

echo "slurm_roundtrip: sbatch --wait --array=0-$((ncells - 1))"
start=$(date +%s)
sbatch --wait --array=0-$((ncells - 1)) --chdir="$work" --output="$work/slurm/job-%A_%a.out" \
  "$src/scripts/slurm/sweep.sbatch" "$work/slurm/plan.json" "$exe" >"$work/sbatch.txt" 2>&1
rc=$?
cat "$work/sbatch.txt"
[[ $rc -eq 0 ]] || fail "sbatch --wait exited $rc"
echo "slurm_roundtrip: array job done in $(( $(date +%s) - start )) s"
jobid=$(awk '/Submitted batch job/ {print $4}' "$work/sbatch.txt")
nout=$(ls "$work/slurm"/job-"$jobid"_*.out 2>/dev/null | wc -l)
[[ $nout -eq $ncells ]] || fail "expected $ncells task outputs of job $jobid, found $nout"
grep -h "cavebench-sweep: job" "$work/slurm"/job-"$jobid"_*.out

"$exe" collect "$work/slurm" || fail "collect failed"
python3 - "$work/local/results.csv" "$work/slurm/results.csv" <<'EOF' || fail "results differ"
import csv, sys
wall = {"wall_time_s", "real_time_factor"}
def load(p):
    rows = list(csv.DictReader(open(p)))
    return [{k: v for k, v in r.items() if k not in wall} for r in rows]
a, b = load(sys.argv[1]), load(sys.argv[2])
if a != b:
    for ra, rb in zip(a, b):
        for k in ra:
            if ra[k] != rb.get(k):
                print(f"  cell {ra['id']}: {k}: local {ra[k]!r}, slurm {rb.get(k)!r}")
    sys.exit(1)
# Every cell ran its mission to a clean end (the waypoint route flown, or the time limit), with no
# collision, stuck or failure: a crashed job must not pass as "equal" just because both failed.
if not all(r["status"] in ("time_limit", "completed") for r in a):
    print("  unexpected statuses:", [r["status"] for r in a]); sys.exit(1)
print(f"slurm_roundtrip: {len(a)} cells, results.csv equal to the local sweep (wall-clock columns aside)")
EOF
echo "slurm_roundtrip: PASS"
