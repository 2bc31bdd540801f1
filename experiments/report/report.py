#!/usr/bin/python3
"""canopy report: tables and plots for a batch directory or a directory of batches.

Usage: report.py DIR
A batch is a directory holding summary.csv and summary.json (written by `canopy batch`).
DIR is either one batch, a directory whose subdirectories are batches (one per variant), or a
sweep (DIR/sweep.json, written by `canopy sweep`): then every metric is plotted against the
swept parameter, one line per scenario, with 95 % intervals for the success rate.
If DIR/paper.json exists ({"variant": {"success": 0.85, "e_dist_mean": 0.39, ...}}), the
paper's figures are put beside ours. Writes DIR/report.md and DIR/plots/*.png.
Runs on Debian's python3 with python3-matplotlib.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METRICS = [
    ("e_dist_mean", "e_dist mean (m)"),
    ("e_dist_max", "e_dist max (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("fov_overlap_rate_mean", "FOV overlap rate"),
    ("fov_overlap_rate_planned_mean", "FOV overlap rate of the yaw plans"),
    ("mean_speed_mps", "mean speed (m/s)"),
    ("flight_time_s", "flight time (s)"),
    ("bandwidth_map_kbps", "map bandwidth (kbps/UAV)"),
    ("bandwidth_consensus_kbps", "consensus bandwidth (kbps/UAV)"),
    ("bandwidth_dpso_kbps", "DPSO bandwidth (kbps/UAV)"),
    ("bandwidth_total_kbps", "total bandwidth (kbps/UAV)"),
]


class BadData(Exception):
    """A batch file that cannot be reported on; the message names the file (and line)."""


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise BadData(f"{path}:{e.lineno}: not valid JSON ({e.msg})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadData(f"{path}: cannot be read ({e})") from None


def number(value, where):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise BadData(f"{where}: expected a number, got {str(value)[:40]!r}") from None
    if math.isinf(x):
        raise BadData(f"{where}: expected a finite number, got {str(value)[:40]!r}")
    return x


def load_batch(path):
    summary_path = os.path.join(path, "summary.json")
    summary = load_json(summary_path)
    if not isinstance(summary, dict) or not isinstance(summary.get("success"), dict):
        raise BadData(f"{summary_path}: expected an object with a 'success' object")
    trials = summary.get("trials")
    if not isinstance(trials, int) or isinstance(trials, bool) or trials < 0:
        raise BadData(f"{summary_path}: 'trials' must be a non-negative integer")
    for key in ("rate", "wilson95_low", "wilson95_high"):
        number(summary["success"].get(key), f"{summary_path}: success.{key}")
    causes = summary.get("failure_causes", {})
    if not isinstance(causes, dict) or not all(isinstance(v, int) for v in causes.values()):
        raise BadData(f"{summary_path}: 'failure_causes' must map causes to counts")
    csv_path = os.path.join(path, "summary.csv")
    rows = []
    try:
        with open(csv_path, newline="") as f:
            reader = csv.DictReader(f)
            for row in reader:
                if None in row or None in row.values():
                    raise BadData(f"{csv_path}:{reader.line_num}: wrong number of columns")
                for key, _ in METRICS:
                    if row.get(key, "") != "":
                        number(row[key], f"{csv_path}:{reader.line_num}: {key}")
                rows.append(row)
    except csv.Error as e:
        raise BadData(f"{csv_path}: not valid CSV ({e})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadData(f"{csv_path}: cannot be read ({e})") from None
    return summary, rows


def column(rows, key):
    out = []
    for r in rows:
        v = r.get(key, "")
        if v not in ("", None):
            out.append(float(v))
    return out


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}f}"


def mark_paper(ax, names, paper, key, first_x=0):
    """Marks the paper's value of `key` beside each variant that has one (a red diamond)."""
    xs, ys = [], []
    for i, n in enumerate(names):
        v = paper.get(n, {}).get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            xs.append(first_x + i + 0.3)
            ys.append(float(v))
    if xs:
        ax.plot(xs, ys, "D", color="#c22", markersize=7, label="paper", zorder=5)
        ax.legend(fontsize=8)


def sweep_axis(values):
    """The swept values as x positions: the numbers themselves when every value is one, else
    0, 1, 2, ... with the values as tick labels."""
    try:
        xs = [float(v) for v in values]
        if all(math.isfinite(x) for x in xs):
            return xs, None
    except ValueError:
        pass
    return list(range(len(values))), list(values)


def report_sweep(root):
    manifest_path = os.path.join(root, "sweep.json")
    manifest = load_json(manifest_path)
    try:
        param, values = manifest["param"], [str(v) for v in manifest["values"]]
        scenarios = [(sc["name"], list(sc["batches"])) for sc in manifest["scenarios"]]
    except (KeyError, TypeError):
        raise BadData(f"{manifest_path}: expected param, values and scenarios") from None
    if not values or any(len(b) != len(values) for _, b in scenarios):
        raise BadData(f"{manifest_path}: one batch per value and scenario expected")
    data = {}
    for name, batches in scenarios:
        data[name] = []
        for b in batches:
            path = os.path.join(root, b)
            done = os.path.exists(os.path.join(path, "summary.json"))
            data[name].append(load_batch(path) if done else None)
    xs, labels = sweep_axis(values)
    plots = os.path.join(root, "plots")
    os.makedirs(plots, exist_ok=True)
    lines = ["# Canopy sweep", "", f"Source: `{root}`; parameter `{param}`.", ""]
    lines += ["## Success rate (95 % Wilson interval)", "",
              f"| scenario | {' | '.join(f'{param} = {v}' for v in values)} |",
              "|---|" + "---|" * len(values)]
    for name, _ in scenarios:
        cells = []
        for got in data[name]:
            if got is None:
                cells.append("not run")
                continue
            s = got[0]["success"]
            cells.append(f"{100 * s['rate']:.0f} % [{100 * s['wilson95_low']:.0f}, "
                         f"{100 * s['wilson95_high']:.0f}] (n = {got[0]['trials']})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("")

    def finish(fig, ax, key, ylabel):
        ax.set_xlabel(param)
        ax.set_ylabel(ylabel)
        if labels:
            ax.set_xticks(xs)
            ax.set_xticklabels(labels, rotation=30)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(plots, f"sweep_{key}.png"), dpi=120)
        plt.close(fig)
        lines.extend([f"![{key}](plots/sweep_{key}.png)", ""])

    lines += ["## Plots", ""]
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for name, _ in scenarios:
        pts = [(x, g[0]["success"]) for x, g in zip(xs, data[name]) if g is not None]
        if not pts:
            continue
        px = [p[0] for p in pts]
        rate = [p[1]["rate"] for p in pts]
        err = [[max(0.0, r - p[1]["wilson95_low"]) for r, p in zip(rate, pts)],
               [max(0.0, p[1]["wilson95_high"] - r) for r, p in zip(rate, pts)]]
        ax.errorbar(px, rate, yerr=err, marker="o", capsize=4, label=name)
    ax.set_ylim(-0.02, 1.05)
    finish(fig, ax, "success", "success rate (95 % interval)")
    rows_md = []
    for key, label in METRICS:
        series = {}
        for name, _ in scenarios:
            pts = []
            for x, g in zip(xs, data[name]):
                v = column(g[1], key) if g is not None else []
                if v:
                    v = sorted(v)
                    pts.append((x, v[len(v) // 2], v[len(v) // 4], v[(3 * len(v)) // 4]))
            if pts:
                series[name] = pts
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        for name, pts in series.items():
            ax.errorbar([p[0] for p in pts], [p[1] for p in pts],
                        yerr=[[p[1] - p[2] for p in pts], [p[3] - p[1] for p in pts]],
                        marker="o", capsize=3, label=name)
            mean_at = {p[0]: p[1] for p in pts}
            rows_md.append(f"| {name} | {label} | " +
                           " | ".join(fmt(mean_at.get(x)) for x in xs) + " |")
        finish(fig, ax, key, f"{label}: median, quartiles")
    if rows_md:
        lines += ["## Metrics (median over trials, per value)", "",
                  f"| scenario | metric | {' | '.join(values)} |",
                  "|---|---|" + "---|" * len(values)] + rows_md + [""]
    tmp = os.path.join(root, "report.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(root, "report.md"))
    return 0


def main(argv):
    if len(argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    root = argv[1]
    if not os.path.isdir(root):
        sys.stderr.write(f"report: {root}: not a directory\n")
        return 2
    if os.path.exists(os.path.join(root, "sweep.json")):
        return report_sweep(root)
    batches = {}
    if os.path.exists(os.path.join(root, "summary.json")):
        batches[os.path.basename(os.path.normpath(root))] = load_batch(root)
    else:
        for name in sorted(os.listdir(root)):
            sub = os.path.join(root, name)
            if os.path.isdir(sub) and os.path.exists(os.path.join(sub, "summary.json")):
                batches[name] = load_batch(sub)
    if not batches:
        sys.stderr.write(f"report: {root}: no batch (summary.json) found\n")
        return 2
    paper = {}
    if os.path.exists(os.path.join(root, "paper.json")):
        paper = load_json(os.path.join(root, "paper.json"))
        if not isinstance(paper, dict) or not all(isinstance(v, dict) for v in paper.values()):
            raise BadData(f"{os.path.join(root, 'paper.json')}: expected an object of variants")
    plots = os.path.join(root, "plots")
    os.makedirs(plots, exist_ok=True)
    names = list(batches)

    lines = ["# Canopy report", "", f"Source: `{root}`", ""]
    lines += ["## Success rate (95 % Wilson interval)", ""]
    header = "| variant | trials | success | 95 % interval |"
    sep = "|---|---|---|---|"
    if paper:
        header += " paper success |"
        sep += "---|"
    lines += [header, sep]
    for n in names:
        s = batches[n][0]["success"]
        row = (f"| {n} | {batches[n][0]['trials']} | {100 * s['rate']:.0f} % | "
               f"[{100 * s['wilson95_low']:.0f}, {100 * s['wilson95_high']:.0f}] % |")
        if paper:
            p = paper.get(n, {}).get("success")
            row += f" {100 * p:.0f} % |" if p is not None else " - |"
        lines.append(row)
    lines.append("")

    causes = sorted({c for n in names for c in batches[n][0].get("failure_causes", {})})
    if causes:
        lines += ["## Why trials failed (first collision, or how time ran out)", ""]
        lines += ["| variant | " + " | ".join(causes) + " |", "|" + "---|" * (len(causes) + 1)]
        for n in names:
            got = batches[n][0].get("failure_causes", {})
            lines.append(f"| {n} | " + " | ".join(str(got.get(c, 0)) for c in causes) + " |")
        lines.append("")

    lines += ["## Metrics (mean over trials; median in brackets)", ""]
    present = [(k, label) for k, label in METRICS if any(column(batches[n][1], k) for n in names)]
    header = "| variant | " + " | ".join(label for _, label in present) + " |"
    lines += [header, "|" + "---|" * (len(present) + 1)]
    for n in names:
        cells = []
        for k, _ in present:
            v = column(batches[n][1], k)
            if v:
                med = sorted(v)[len(v) // 2]
                cells.append(f"{fmt(sum(v) / len(v))} ({fmt(med)})")
            else:
                cells.append("-")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    lines.append("")
    if paper:
        lines += ["## Beside the paper", "", "| variant | metric | ours (mean) | paper |",
                  "|---|---|---|---|"]
        for n in names:
            for k, pv in sorted(paper.get(n, {}).items()):
                if k == "success":
                    ours = batches[n][0]["success"]["rate"]
                else:
                    v = column(batches[n][1], k)
                    ours = sum(v) / len(v) if v else None
                lines.append(f"| {n} | {k} | {fmt(ours, 4)} | {fmt(pv, 4)} |")
        lines.append("")
    rtf = [batches[n][0].get("real_time_factor_median") for n in names]
    if any(r is not None for r in rtf):
        lines += ["## Real-time factor (median per variant)", ""]
        lines += [f"- {n}: {fmt(r, 1)}x" for n, r in zip(names, rtf) if r is not None]
        lines.append("")

    # Plots.
    fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(names)), 3.5))
    rates = [batches[n][0]["success"]["rate"] for n in names]
    lo = [r - batches[n][0]["success"]["wilson95_low"] for n, r in zip(names, rates)]
    hi = [batches[n][0]["success"]["wilson95_high"] - r for n, r in zip(names, rates)]
    ax.bar(names, rates, yerr=[lo, hi], capsize=4, color="#4a7", label="Canopy")
    mark_paper(ax, names, paper, "success")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "success.png"), dpi=120)
    plt.close(fig)
    lines += ["## Plots", "", "![success](plots/success.png)", ""]
    for key, label in present:
        data = [column(batches[n][1], key) for n in names]
        if not any(data):
            continue
        fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(names)), 3.5))
        ax.boxplot([d if d else [float("nan")] for d in data], labels=names)
        mark_paper(ax, names, paper, key, first_x=1)
        if key.startswith("bandwidth"):
            ax.set_yscale("symlog", linthresh=1.0)  # raw clouds are 100x the GMMs
        ax.set_ylabel(label)
        ax.tick_params(axis="x", rotation=30)
        fig.tight_layout()
        fig.savefig(os.path.join(plots, f"{key}.png"), dpi=120)
        plt.close(fig)
        lines += [f"![{key}](plots/{key}.png)", ""]
    tmp = os.path.join(root, "report.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(root, "report.md"))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except BadData as e:
        sys.stderr.write(f"report: {e}\n")
        sys.exit(2)
