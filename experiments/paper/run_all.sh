#!/usr/bin/env bash
# Reproduces the paper's results (PAPER.md section 5): every scenario of this folder as a batch
# of seeded trials, then one report that puts our numbers beside the paper's.
#   experiments/paper/run_all.sh [OUT_DIR] [TRIALS] [JOBS] [ENGINE]
# Defaults: runs/paper, 20 trials per cell (the paper's), jobs = cores, engine local.
# Resumable: finished trials are kept. Diamond in the forest (Table I and II's first column)
# is table1_gmm_stgo.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-$root/runs/paper}"
trials="${2:-20}"
jobs="${3:-$(nproc)}"
engine="${4:-local}"
if [[ "${CANOPY_SKIP_SETUP:-0}" != 1 ]]; then "$root/scripts/setup.sh"; fi
canopy="${CANOPY_BUILD_DIR:-$root/build/release}/experiments/canopy"
mkdir -p "$out"
for scenario in "$here"/*.yaml; do
  name="$(basename "$scenario" .yaml)"
  "$canopy" batch "$scenario" --trials "$trials" --jobs "$jobs" --engine "$engine" \
    --first-seed 1 --out "$out/$name"
done
cp "$here/paper.json" "$out/paper.json"
"$canopy" report "$out"
echo "paper reproduction: $out/report.md"
