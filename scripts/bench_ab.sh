#!/usr/bin/env bash
# A/B comparison of two canopy_bench builds on a shared, noisy machine: each benchmark runs
# alternately on A and B, ROUNDS times each, and the median of the rounds is reported with the
# rounds themselves, so a burst of load on the machine shows instead of skewing one side.
#
#   scripts/bench_ab.sh OLD/canopy_bench NEW/canopy_bench 'BM_EsdfUpdate_FullWindow' 'BM_Dpso/' ...
#
# Env: ROUNDS (3), MIN_TIME (1, seconds per run). Prints one CSV line per benchmark:
# name,unit,median_a,median_b,a_over_b,rounds_a,rounds_b
set -euo pipefail
if [[ $# -lt 3 ]]; then
  echo "usage: $0 BENCH_A BENCH_B FILTER [FILTER...]" >&2
  exit 2
fi
a="$1"
b="$2"
shift 2
rounds="${ROUNDS:-3}"
min_time="${MIN_TIME:-1}"
raw="$(mktemp)"
trap 'rm -f "$raw"' EXIT
for filter in "$@"; do
  for ((r = 0; r < rounds; ++r)); do
    for side in a b; do
      bin="$a"
      [[ "$side" == b ]] && bin="$b"
      "$bin" --benchmark_filter="$filter" --benchmark_min_time="$min_time" \
        --benchmark_format=csv 2>/dev/null | grep '^"BM_' | sed "s/^/$side,/" >>"$raw" || true
    done
  done
done
python3 - "$raw" <<'EOF'
import collections, csv, statistics, sys
runs = collections.defaultdict(list)
unit = {}
for row in csv.reader(open(sys.argv[1])):
    runs[(row[1], row[0])].append(float(row[4]))  # CPU time
    unit[row[1]] = row[5]
print("name,unit,median_a,median_b,a_over_b,rounds_a,rounds_b")
for name in sorted(unit):
    a, b = runs.get((name, "a"), []), runs.get((name, "b"), [])
    ma = statistics.median(a) if a else float("nan")
    mb = statistics.median(b) if b else float("nan")
    fmt = lambda xs: " ".join(f"{x:.3g}" for x in xs)
    print(f"{name},{unit[name]},{ma:.4g},{mb:.4g},{ma / mb if a and b else float('nan'):.2f},"
          f"{fmt(a)},{fmt(b)}")
EOF
