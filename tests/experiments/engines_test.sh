#!/usr/bin/env bash
# Batch engines: local, GNU parallel and a single-node Slurm on loopback give identical
# summaries for the same seeds, and a resumed batch equals an uninterrupted one, also when a
# trial's metrics.json is empty or corrupt. A killed batch leaves no trial running, and the
# folders of writers that died are cleaned up.
#   engines_test.sh CANOPY_EXE
set -euo pipefail
canopy="$1"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="$(mktemp -d /tmp/canopy_engines.XXXXXX)"
cleanup() {
  if [[ -n "${slurm_started:-}" ]]; then slurm_local_stop "$work/slurm"; fi
  rm -rf "$work"
}
trap cleanup EXIT

scenario="$work/short.yaml"
cat > "$scenario" <<YAML
name: engines_short
seed: 100
world: {generator: empty}
mission: {mode: reference, num_uavs: 2, spacing: 3.0, time_limit_s: 1.0,
          reference: {type: circle, radius: 1.0, peak_speed: 1.0}}
rates: {record_hz: 20}
YAML

fail() { echo "engines_test: FAIL: $*" >&2; exit 1; }

"$canopy" batch "$scenario" --trials 4 --jobs 2 --engine local --out "$work/local"
[[ -f "$work/local/summary.csv" ]] || fail "local: no summary.csv"
[[ $(tail -n +2 "$work/local/summary.csv" | wc -l) -eq 4 ]] || fail "local: expected 4 rows"

# Resume: 2 trials, then 4 with the first two kept, equals the uninterrupted run.
"$canopy" batch "$scenario" --trials 2 --engine local --out "$work/resumed"
stamp=$(stat -c %Y "$work/resumed/trial_0000/metrics.json")
"$canopy" batch "$scenario" --trials 4 --engine local --out "$work/resumed" 2> "$work/resume.log"
grep -q "resuming, 2 trials already done" "$work/resume.log" || fail "resume not detected"
[[ $(stat -c %Y "$work/resumed/trial_0000/metrics.json") == "$stamp" ]] || fail "trial 0 was rerun"
cmp "$work/local/summary.csv" "$work/resumed/summary.csv" || fail "resumed != uninterrupted"

# A corrupt or empty metrics.json is no finished trial: the resume runs it again.
: > "$work/resumed/trial_0001/metrics.json"
echo '{"success": "yes"' > "$work/resumed/trial_0002/metrics.json"
"$canopy" batch "$scenario" --trials 4 --engine local --out "$work/resumed" 2> "$work/resume2.log"
grep -q "resuming, 2 trials already done" "$work/resume2.log" || fail "corrupt trials counted done"
cmp "$work/local/summary.csv" "$work/resumed/summary.csv" || fail "rerun corrupt != uninterrupted"
# The progress line counts the successes of the whole batch, the kept trials' included.
successes=$(tail -n +2 "$work/resumed/summary.csv" | awk -F, '$4 == 1' | wc -l)
grep -q "batch: 4/4 done, $successes successes so far" "$work/resume2.log" ||
  fail "progress does not count the kept trials' successes ($successes in the summary)"

# Killing a batch stops its trials (no orphans keep running) and the batch ends by the signal.
long="$work/long.yaml"
sed -e 's/time_limit_s: 1.0/time_limit_s: 3000.0/' -e 's/engines_short/engines_long/' \
  "$scenario" > "$long"
children_of() { awk -v p="$1" '$4 == p {print $1}' /proc/[0-9]*/stat 2>/dev/null || true; }
"$canopy" batch "$long" --trials 4 --jobs 2 --engine local --out "$work/killed" 2>/dev/null &
batch_pid=$!
children=""
for _ in $(seq 100); do
  children=$(children_of "$batch_pid")
  [[ $(echo "$children" | wc -w) -ge 2 ]] && break
  sleep 0.1
done
[[ $(echo "$children" | wc -w) -ge 2 ]] || fail "the batch started no two trials"
kill -TERM "$batch_pid"
rc=0
wait "$batch_pid" || rc=$?
[[ $rc -eq 143 ]] || fail "a batch killed by SIGTERM exited $rc, not 143"
for c in $children; do
  for _ in $(seq 50); do kill -0 "$c" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$c" 2>/dev/null && fail "trial process $c outlived its batch"
done

# Under nohup a SIGHUP stays ignored: the batch goes on.
nohup "$canopy" batch "$long" --trials 4 --jobs 2 --engine local --out "$work/nohup" \
  >/dev/null 2>&1 &
batch_pid=$!
sleep 0.5
kill -HUP "$batch_pid"
sleep 0.5
kill -0 "$batch_pid" 2>/dev/null || fail "a SIGHUP stopped a batch started under nohup"
kill -TERM "$batch_pid"
wait "$batch_pid" || true

# A trial's temporary folder left by a writer that died is removed by the next writer of that
# trial; a live writer's, or one holding more than plain files, is left alone.
true & dead=$!
wait "$dead"
mkdir -p "$work/stale" "$work/stale/.trial_0000.partial-${dead}-abcdef" \
  "$work/stale/.trial_0001.partial-$$-abcdef" "$work/stale/.trial_0002.partial-${dead}-ghijkl/sub"
echo half > "$work/stale/.trial_0000.partial-${dead}-abcdef/trajectory.csv"
"$canopy" batch "$scenario" --trials 3 --engine local --out "$work/stale" 2>/dev/null
[[ ! -e "$work/stale/.trial_0000.partial-${dead}-abcdef" ]] || fail "dead writer's folder kept"
[[ -d "$work/stale/.trial_0001.partial-$$-abcdef" ]] || fail "a live writer's folder was removed"
[[ -d "$work/stale/.trial_0002.partial-${dead}-ghijkl/sub" ]] || fail "a non-plain folder removed"

# GNU parallel.
if ! command -v parallel >/dev/null; then fail "GNU parallel not installed (scripts/setup.sh)"; fi
"$canopy" batch "$scenario" --trials 4 --jobs 2 --engine parallel --out "$work/parallel"
cmp "$work/local/summary.csv" "$work/parallel/summary.csv" || fail "parallel != local"

# Slurm on loopback.
if ! command -v slurmctld >/dev/null; then fail "slurm-wlm not installed (scripts/setup.sh)"; fi
if [[ $(id -u) -ne 0 ]]; then
  echo "engines_test: slurm part needs root; skipped" >&2
else
  # shellcheck source=slurm_local.sh
  source "$here/slurm_local.sh"
  slurm_local_start "$work/slurm"
  slurm_started=1
  "$canopy" batch "$scenario" --trials 4 --engine slurm --out "$work/slurm_batch"
  cmp "$work/local/summary.csv" "$work/slurm_batch/summary.csv" || fail "slurm != local"
fi

# Report from the small batches (a directory of batches).
mkdir -p "$work/set"
cp -r "$work/local" "$work/set/local"
cp -r "$work/parallel" "$work/set/parallel"
"$canopy" report "$work/set"
[[ -s "$work/set/report.md" ]] || fail "no report.md"
[[ -s "$work/set/plots/success.png" ]] || fail "no success plot"
grep -q "| local | 4 |" "$work/set/report.md" || fail "report lacks the local row"

# A corrupt summary is bad input: exit 2 with the file named, no Python traceback.
expect_bad_report() {  # DESCRIPTION FILE_SUFFIX
  local rc=0
  "$canopy" report "$work/bad" 2> "$work/bad.log" || rc=$?
  [[ $rc == 2 ]] || fail "report on $1 exited $rc: $(cat "$work/bad.log")"
  grep -q "$work/bad/$2" "$work/bad.log" || fail "report on $1 does not name $2: $(cat "$work/bad.log")"
  if grep -q Traceback "$work/bad.log"; then fail "report on $1 gave a traceback"; fi
}
rm -rf "$work/bad"; cp -r "$work/local" "$work/bad"
echo '{"trials": 4, "success": ' > "$work/bad/summary.json"
expect_bad_report "a truncated summary.json" "summary.json:"
rm -rf "$work/bad"; cp -r "$work/local" "$work/bad"
sed -i '3s/,[^,]*//' "$work/bad/summary.csv"   # a row one column short
expect_bad_report "a short summary.csv row" "summary.csv:3"
rm -rf "$work/bad"; cp -r "$work/local" "$work/bad"
sed -i '2s/\([^,]*,[^,]*,[^,]*,[^,]*,[^,]*,[^,]*,\)[^,]*/\1fast/' "$work/bad/summary.csv"
expect_bad_report "a word for a number in summary.csv" "summary.csv:2"
# canopy sweep: one batch per value and scenario, each the batch of its own scenario; a report
# that plots the metrics against the value; a resumed sweep reruns nothing; bad keys and values
# exit 2 before anything is written.
sed 's/name: engines_short/name: engines_other/' "$scenario" > "$work/other.yaml"
"$canopy" sweep "$scenario" "$work/other.yaml" --param mission.time_limit_s --values 0.5,1.0 \
  --trials 2 --out "$work/sweep" 2> "$work/sweep.log" || fail "sweep: $(cat "$work/sweep.log")"
[[ -f "$work/sweep/sweep.json" && -f "$work/sweep/report.md" ]] || fail "sweep: no sweep.json/report"
[[ -f "$work/sweep/plots/sweep_success.png" && -f "$work/sweep/plots/sweep_flight_time_s.png" ]] ||
  fail "sweep: plots missing"
for point in time_limit_s_0.5 time_limit_s_1.0; do
  for name in engines_short engines_other; do
    [[ $(tail -n +2 "$work/sweep/$name/$point/summary.csv" | wc -l) -eq 2 ]] ||
      fail "sweep: $name/$point: expected 2 trials"
  done
done
# The point at 1.0 s is the batch of the scenario with that value.
"$canopy" batch "$work/sweep/engines_short/time_limit_s_1.0.yaml" --trials 2 --out "$work/point"
cut -d, -f2- "$work/point/summary.csv" > "$work/point.csv"
cut -d, -f2- "$work/sweep/engines_short/time_limit_s_1.0/summary.csv" > "$work/swept.csv"
cmp "$work/point.csv" "$work/swept.csv" || fail "sweep: a point differs from its batch"
grep -q "flight time (s) | 0.500 | 1.000" "$work/sweep/report.md" || fail "sweep: report table"
"$canopy" sweep "$scenario" "$work/other.yaml" --param mission.time_limit_s --values 0.5,1.0 \
  --trials 2 --out "$work/sweep" 2> "$work/sweep2.log"
[[ $(grep -c "resuming, 2 trials already done" "$work/sweep2.log") -eq 4 ]] || fail "sweep resume"
rc=0
"$canopy" sweep "$scenario" --param mission.time_limit_s --values 1 --trials 1 --engine bogus \
  --out "$work/badengine" 2> "$work/bad.log" || rc=$?
[[ $rc == 2 ]] || fail "sweep --engine bogus exited $rc"
[[ ! -e "$work/badengine" ]] || fail "sweep with a bad engine wrote its directory"
for bad in "--param mission.time_limits --values 1" "--param mission.time_limit_s --values 1,-1"; do
  rc=0
  # shellcheck disable=SC2086
  "$canopy" sweep "$scenario" $bad --trials 1 --out "$work/badsweep" 2> "$work/bad.log" || rc=$?
  [[ $rc == 2 ]] || fail "sweep $bad exited $rc"
  grep -q -- "^--\(param\|values\):[12]: mission.time_limit" "$work/bad.log" ||
    fail "sweep $bad: $(cat "$work/bad.log")"
  [[ ! -e "$work/badsweep" ]] || fail "sweep $bad wrote its directory"
done
echo "engines_test: 1 passed, 0 failed"
