#!/usr/bin/env bash
# scripts/profile.sh's repeat and A/B modes, on 3 s missions: the rounds and builds take turns
# (round by round, the builds alternating), every run's profile lands in runs.tsv, the closing
# table's medians are those of the runs (recomputed here with awk), it says when every
# run of a build flew the same flight and when two builds flew different ones (a wrapper "build"
# that adds range noise), and bad options end with exit code 2 before anything is written.
# Usage: profile_script_test.sh CAVEBENCH WORKDIR
set -uo pipefail

exe=$(readlink -f "${1:?usage: $0 CAVEBENCH WORKDIR}")
work=${2:?usage: $0 CAVEBENCH WORKDIR}
src=${CAVEBENCH_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}
script="$src/scripts/profile.sh"
fail() {
  echo "profile_script_test: FAIL: $*" >&2
  exit 1
}
rm -rf "$work"
mkdir -p "$work"
short=(--set mission.duration_s=3 --set "mission.checkpoints_s=[3]" --set mission.return_home=false)

# Bad options: exit code 2, a message naming the option, no output directory.
for bad in "--repeat 0" "--repeat x" "--binary $work/no_such_binary"; do
  # shellcheck disable=SC2086
  msg=$("$script" "$work/bad" $bad "${short[@]}" 2>&1 >/dev/null)
  rc=$?
  [[ $rc -eq 2 ]] || fail "'$bad': exit code $rc, expected 2"
  [[ $msg == *"profile.sh:"* ]] || fail "'$bad': no message ($msg)"
  [[ ! -e $work/bad ]] || fail "'$bad' wrote $work/bad"
done

# The A/B mode: two rounds, the same build twice, the pipelined loop only.
"$script" "$work/ab" --repeat 2 --binary "$exe" --binary "$exe" --pipeline-only "${short[@]}" > "$work/ab.log" 2>&1 ||
  fail "profile.sh failed: $(tail -n 5 "$work/ab.log")"
tsv="$work/ab/runs.tsv"
[[ -f $tsv ]] || fail "no runs.tsv"
order=$(awk -F'\t' 'NR > 1 { printf "%s/%s/%s ", $4, $1, $3 }' "$tsv")
[[ $order == "1/1/true 1/2/true 2/1/true 2/2/true " ]] || fail "runs not interleaved round by round: $order"
awk -F'\t' 'NR > 1 && !($6 > 0 && $7 > 0 && $8 != "" && $10 != "") { bad = 1 } END { exit bad }' "$tsv" ||
  fail "a run without its profile figures: $(cat "$tsv")"
for b in 1 2; do
  # The median of the two runs: their mean, printed to one decimal as the table does.
  want=$(awk -F'\t' -v b=$b 'NR > 1 && $1 == b { s += $6; n++ } END { printf "%.1f", s / n }' "$tsv")
  line=$(grep "  build $b (" "$work/ab.log") || fail "no table line for build $b"
  [[ $line == *"2 run(s), real-time factor median $want ("* ]] || fail "build $b: median not $want: $line"
  [[ $line == *"the same flight in every run: "* ]] || fail "build $b: the same scenario flew different flights: $line"
done
! grep -q "different flights" "$work/ab.log" || fail "one build twice reported as two flights"

# A build that flies differently (range noise added by a wrapper) is reported as such.
printf '#!/usr/bin/env bash\nexec "%s" "$@" --set sensor.noise_std_m=0.05\n' "$exe" > "$work/noisy"
chmod +x "$work/noisy"
"$script" "$work/noisy_ab" --binary "$exe" --binary "$work/noisy" --pipeline-only "${short[@]}" > "$work/noisy.log" 2>&1 ||
  fail "profile.sh failed: $(tail -n 5 "$work/noisy.log")"
grep -q "map_pipeline=true: the builds flew different flights" "$work/noisy.log" ||
  fail "different flights not reported: $(tail -n 4 "$work/noisy.log")"
echo "profile_script_test: ok"
