#!/usr/bin/env bash
# The CLI never removes what it did not write, and never hands a path to a shell.
#   cli_safety_test.sh CANOPY_EXE
set -euo pipefail
canopy="$(realpath "$1")"
work="$(mktemp -d /tmp/canopy_cli_safety.XXXXXX)"
log="$(mktemp /tmp/canopy_cli_safety_log.XXXXXX)"
trap 'rm -rf "$work" "$log"' EXIT
cd "$work"
fail() { echo "cli_safety_test: FAIL: $*" >&2; exit 1; }
# Exit status of a command that is expected to fail, without tripping set -e.
status() { local rc=0; "$@" >"$log" 2>&1 || rc=$?; echo "$rc"; }
# Every path under the work folder, and every file's checksum.
snapshot() { (cd "$work" && find . | sort && find . -type f -print0 | sort -z | xargs -0 md5sum); }

cat > short.yaml <<YAML
name: cli_short
world: {generator: empty}
mission: {mode: reference, num_uavs: 1, time_limit_s: 0.2, reference: {type: hover}}
outputs: {topdown: false}
YAML

# 1. --out at a folder of user files: refused, exit 1, every file kept.
mkdir -p v/sub
echo thesis > v/notes.txt
echo data > v/sub/data.csv
echo text > file.txt
mkdir -p deep/er
before="$(snapshot)"
[[ $(status "$canopy" run short.yaml --out v) == 1 ]] || fail "--out v: expected exit 1"
grep -q "not a run directory" "$log" || fail "--out v: no clear message: $(cat "$log")"
[[ $(status "$canopy" run short.yaml --out file.txt) == 1 ]] || fail "--out file.txt: expected exit 1"
[[ $(cd deep/er && status "$canopy" run ../../short.yaml --out ../..) == 1 ]] ||
  fail "--out at an ancestor of the working directory: expected exit 1"
[[ $(status "$canopy" run short.yaml --out .) == 1 ]] || fail "--out .: expected exit 1"
[[ "$(snapshot)" == "$before" ]] || fail "a refused run changed the user's files"

# 2. A previous run is replaced; a run directory holding a user file is not.
"$canopy" run short.yaml --out r 2>/dev/null
[[ -f r/metrics.json ]] || fail "no run written to r"
"$canopy" run short.yaml --out r 2>/dev/null || fail "rerun into a previous run directory failed"
echo mine > r/analysis.txt
[[ $(status "$canopy" run short.yaml --out r) == 1 ]] || fail "run over a user file: expected exit 1"
[[ $(cat r/analysis.txt) == mine ]] || fail "the user's file in r was touched"

# 3. The default output path is built from a sanitised name.
mkdir -p a/b
sed 's/^name: .*/name: ..\/..\/escaped/' short.yaml > a/b/escape.yaml
(cd a/b && "$canopy" run escape.yaml 2>/dev/null)
[[ -f "a/b/runs/_.._escaped_seed1/metrics.json" ]] || fail "sanitised default path not used"
[[ -z "$(find "$work" -maxdepth 2 -name '*escaped*' -not -path "$work/a/*")" ]] ||
  fail "the name escaped runs/"

# 4. canopy report and batch with directory names a shell would interpret.
for name in "x';touch INJECTED;'" "it's" 'a "b" $(touch INJECTED2)'; do
  "$canopy" batch short.yaml --trials 1 --out "$name" 2>/dev/null || fail "batch into '$name'"
  rc=$(status "$canopy" report "$name")
  [[ $rc == 0 ]] || fail "report of '$name' exited $rc: $(cat "$log")"
  [[ -s "$name/report.md" ]] || fail "report of '$name' wrote no report.md"
done
[[ ! -e INJECTED && ! -e INJECTED2 ]] || fail "a directory name was run as a command"
# 5. canopy render refuses a damaged log with its file and line, exit 2, and writes nothing.
"$canopy" run short.yaml --out damaged 2>/dev/null
awk -F, -v OFS=, 'NR == 3 {$3 = "nan"} {print}' damaged/trajectory.csv > damaged/t.csv
mv damaged/t.csv damaged/trajectory.csv
rc=$(status "$canopy" render damaged --view top --out damaged/frame.png)
[[ $rc == 2 ]] || fail "render of a NaN position exited $rc: $(cat "$log")"
grep -q "trajectory.csv:3: column px" "$log" || fail "render: no file:line: $(cat "$log")"
[[ ! -e damaged/frame.png ]] || fail "render of a damaged log wrote a frame"
# 6. A scenario "file" that never ends is refused after a bounded read, exit 2.
rc=$(status timeout 20 "$canopy" validate /dev/zero)
[[ $rc == 2 ]] || fail "validate /dev/zero exited $rc: $(cat "$log")"
grep -q "/dev/zero:0: <file>: larger than 1 MiB" "$log" || fail "validate /dev/zero: $(cat "$log")"
# 7. A world file that is missing, never ends, or holds a number out of range: exit 2, named.
printf '{"format_version": 1, "name": "x", "ground_z": 1e999}\n' > bad_world.json
for world in missing.json /dev/zero bad_world.json; do
  printf 'name: w\nworld: {generator: file, file: %s}\nstart: [0, 0, 1]\ngoal: [5, 0, 1]\n' \
    "$world" > world_file.yaml
  rc=$(status timeout 60 "$canopy" validate world_file.yaml)
  [[ $rc == 2 ]] || fail "validate with world file $world exited $rc: $(cat "$log")"
  grep -q "$(basename "$world")" "$log" || fail "world file $world not named: $(cat "$log")"
done
# 8. A forest that cannot be placed (more trees than fit): exit 2, naming the section.
printf 'name: f\nworld: {generator: forest, forest: {num_trees: 5000}}\n' > crowded.yaml
rc=$(status "$canopy" validate crowded.yaml)
[[ $rc == 2 ]] || fail "validate of an unplaceable forest exited $rc: $(cat "$log")"
grep -q "crowded.yaml:0: world.forest: cannot be generated" "$log" || fail "forest: $(cat "$log")"
# 9. A run directory whose log never ends is refused after a bounded read, exit 2.
cp -r damaged endless && rm endless/trajectory.csv && ln -s /dev/zero endless/trajectory.csv
rc=$(status timeout 120 "$canopy" render endless --view top --out endless/frame.png)
[[ $rc == 2 ]] || fail "render of an endless log exited $rc: $(cat "$log")"
grep -q "trajectory.csv: larger than" "$log" || fail "render of an endless log: $(cat "$log")"
# 10. Bad batch options are bad input (exit 2, the option named), before anything runs.
for opts in "--trials 0" "--trials 2 --jobs 0" "--trials 2 --engine bogus"; do
  # shellcheck disable=SC2086
  rc=$(status "$canopy" batch short.yaml $opts --out badopts)
  [[ $rc == 2 ]] || fail "batch $opts exited $rc: $(cat "$log")"
  grep -q "canopy: bad input: --" "$log" || fail "batch $opts: option not named: $(cat "$log")"
  [[ ! -e badopts ]] || fail "batch $opts wrote its directory"
done
echo "cli_safety_test: passed"
