#!/usr/bin/env bash
# Success of the full-system diamond against packet loss and latency (docs/results.md):
#   experiments/diagnostics/network_sweep.sh [OUT_DIR] [TRIALS] [JOBS]
# One batch per point (loss at 0.2 s latency, latency at no loss), then summary.csv and
# network.png (needs python3-matplotlib) in OUT_DIR. Resumable like every batch.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-$root/runs/network_sweep}"
trials="${2:-20}"
jobs="${3:-$(nproc)}"
canopy="${CANOPY_BUILD_DIR:-$root/build/release}/experiments/canopy"
mkdir -p "$out"
points=()
for loss in 0 0.1 0.3 0.5; do points+=("$loss 0.2"); done
for latency in 0.005 0.1 0.3; do points+=("0 $latency"); done
header="loss,latency_s,trials,successes,uav_collisions,obstacle_collisions,time_limit"
echo "$header" > "$out/summary.csv"
for point in "${points[@]}"; do
  read -r loss latency <<< "$point"
  name="loss${loss}_latency${latency}"
  scenario="$out/$name.yaml"
  sed -e "s/^name: .*/name: $name/" "$root/experiments/paper/table1_gmm_stgo.yaml" > "$scenario"
  echo "network: {loss_probability: $loss, latency_s: $latency}" >> "$scenario"
  "$canopy" batch "$scenario" --trials "$trials" --jobs "$jobs" --first-seed 1 --out "$out/$name"
  python3 - "$out/$name" "$loss" "$latency" >> "$out/summary.csv" <<'PY'
import json, os, sys
d, loss, latency = sys.argv[1:4]
n = s = uav = obst = slow = 0
for t in sorted(os.listdir(d)):
    if not t.startswith("trial_"):
        continue
    m = json.load(open(os.path.join(d, t, "metrics.json")))
    n += 1
    s += bool(m["success"])
    cause = (m.get("failure") or {}).get("cause")
    uav += cause == "uav_collision"
    obst += cause in ("collision_tracking", "collision_braking", "ground_collision")
    slow += cause in ("stalled", "too_slow")
print(f"{loss},{latency},{n},{s},{uav},{obst},{slow}")
PY
done
# Debian's own python3, which sees Debian's python3-matplotlib (as canopy report does).
/usr/bin/python3 - "$out" <<'PY' || echo "network_sweep: no plot (python3-matplotlib missing?)"
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/summary.csv")))
fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), sharey=True)
panels = ((axes[0], "loss", ("latency_s", "0.2"), "packet loss (latency 0.2 s)"),
          (axes[1], "latency_s", ("loss", "0"), "one-way latency, s (no loss)"))
for ax, key, fixed, label in panels:
    pts = sorted((float(r[key]), int(r["successes"]) / int(r["trials"]), int(r["uav_collisions"]))
                 for r in rows if r[fixed[0]] == fixed[1])
    ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label="success")
    ax.plot([p[0] for p in pts], [p[2] / int(rows[0]["trials"]) for p in pts], "x--",
            label="UAV-UAV collision")
    ax.set_xlabel(label)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
axes[0].set_ylabel("fraction of trials")
axes[0].legend()
fig.tight_layout()
fig.savefig(f"{out}/network.png", dpi=110)
PY
echo "network sweep: $out/summary.csv"
