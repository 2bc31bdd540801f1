#!/usr/bin/env python3
"""Scenario fuzz test: seeded mutants of a resolved built-in scenario never crash or hang.

    scenario_fuzz.py CANOPY_EXE [NUM_MUTANTS] [SEED]

The seeds are the resolved scenario.yaml of the built-in `step` (every key spelled out), as
is (reference mission, empty world) and turned into a formation flight through the forest.
Each mutant changes one line (deletes it, renames its key, gives it a wrong type, NaN, inf,
0, -1, 1e308, 1e-300, an octal or hex spelling, a quoted number, garbage bytes, a 200-deep
nesting, or duplicates it). For every mutant `canopy validate` must either exit 2 naming
the mutant's file and a line, or exit 0; a mutant that validates must then run (a 0.3 s
mission) to exit 0 with finite numbers in metrics.json and trajectory.csv. Nothing may exit
otherwise, die on a signal or take longer than the timeout.
"""
import json
import math
import os
import random
import re
import subprocess
import sys
import tempfile

TIMEOUT_S = 60
VALUES = ["nan", ".nan", "inf", "-.inf", "0", "-1", "1e308", "-1e308", "1e-300", "1e999",
          "garbage", "[1, 2]", "{a: 1}", '""', "010", "0x10", "'3'", "true", "~", "[]"]


def fail(msg):
    print("scenario_fuzz: FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def run(cmd):
    try:
        p = subprocess.run(cmd, capture_output=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        fail("timed out after %d s: %s" % (TIMEOUT_S, " ".join(cmd)))
    return p.returncode, p.stderr.decode("utf-8", "replace")


def set_key(lines, key, value):
    """Sets the first top-level-or-nested `key:` scalar line to `value`."""
    for i, line in enumerate(lines):
        m = re.match(r"^(\s*)" + re.escape(key) + r":\s", line)
        if m:
            lines[i] = "%s%s: %s" % (m.group(1), key, value)
            return
    fail("seed scenario has no key " + key)


def mutate(lines, rng):
    """One mutant: a copy of `lines` with one line changed; returns (lines, description)."""
    out = list(lines)
    keyed = [i for i, l in enumerate(out) if re.match(r"^\s*[A-Za-z_0-9]+:", l)]
    i = rng.choice(keyed)
    indent, key, value = re.match(r"^(\s*)([A-Za-z_0-9]+):\s?(.*)$", out[i]).groups()
    op = rng.choice(["delete", "rename", "value", "value", "value", "duplicate", "garbage",
                     "nest"])
    if op == "delete":
        del out[i]
    elif op == "rename":
        out[i] = "%s%s_x: %s" % (indent, key, value)
    elif op == "value":
        v = rng.choice(VALUES)
        if value.startswith("[") and rng.random() < 0.5:  # one element of a list
            items = value.strip("[]").split(",")
            items[rng.randrange(len(items))] = " " + v
            v = "[" + ",".join(items).strip() + "]"
        out[i] = "%s%s: %s" % (indent, key, v)
    elif op == "duplicate":
        out.insert(i + 1, out[i])
    elif op == "garbage":
        junk = "".join(chr(rng.choice([0x1, 0x7f, 0xe9, 0x263a, 0x41, 0x3a, 0x7b]))
                       for _ in range(rng.randint(1, 12)))
        out[i] = "%s%s: %s" % (indent, key, junk)
    else:
        out[i] = "%s%s: %s" % (indent, key, "[" * 200 + "]" * 200)
    return out, "%s %s (line %d)" % (op, key, i + 1)


def finite_outputs(run_dir):
    with open(os.path.join(run_dir, "metrics.json")) as f:
        text = f.read()
    if re.search(r"\b(NaN|Infinity)\b", text):
        return "metrics.json holds NaN or Infinity"
    json.loads(text)
    with open(os.path.join(run_dir, "trajectory.csv")) as f:
        header = f.readline().strip().split(",")
        for n, line in enumerate(f, start=2):
            cells = line.strip().split(",")
            for name, cell in zip(header, cells):
                if name in ("e_dist", "fov_overlap_rate", "ref_yaw"):
                    continue
                if not math.isfinite(float(cell)):
                    return "trajectory.csv:%d: %s = %s" % (n, name, cell)
    return None


def damage(run_dir, rng):
    """Damages one file of a run directory; returns (the file's name, what was done)."""
    name = rng.choice(["trajectory.csv", "trajectory.csv", "metrics.json", "world.json",
                       "scenario.yaml"])
    path = os.path.join(run_dir, name)
    op = rng.choice(["cell", "cell", "truncate", "delete", "garbage"])
    if op == "delete":
        os.remove(path)
        return name, op
    with open(path, "rb") as f:
        data = f.read()
    if op == "truncate":
        data = data[:rng.randrange(len(data))]
    elif op == "garbage":
        data = bytes(rng.randrange(256) for _ in range(rng.randint(1, 64))) + data
    else:  # one cell (csv) or one number (json, yaml) replaced
        text = data.decode("utf-8", "replace")
        numbers = [m.span() for m in re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", text)]
        if numbers:
            a, b = rng.choice(numbers)
            text = text[:a] + rng.choice(VALUES + ["1.5abc", "0.5", "-0"]) + text[b:]
        data = text.encode("utf-8")
    with open(path, "wb") as f:
        f.write(data)
    return name, op


def fuzz_run_directories(canopy, work, good_run, rng, count=12):
    """`canopy render` (one PNG) and `canopy report` on damaged copies of a run and a batch:
    exit 0, or exit 2 naming the damaged file."""
    batch = os.path.join(work, "batch")
    rc, err = run([canopy, "batch", "step", "--trials", "1", "--out", batch])
    if rc != 0:
        fail("the seed batch failed: " + err)
    refused = 0
    for k in range(count):
        d = os.path.join(work, "damaged_%02d" % k)
        subprocess.run(["cp", "-r", good_run, d], check=True)
        name, op = damage(d, rng)
        rc, err = run([canopy, "render", d, "--view", "top", "--out", os.path.join(d, "f.png")])
        if rc not in (0, 2) or (rc == 2 and name not in err):
            fail("render of %s (%s %s) exited %d: %s" % (d, op, name, rc, err.strip()[:300]))
        refused += rc == 2
        b = os.path.join(work, "damaged_batch_%02d" % k)
        subprocess.run(["cp", "-r", batch, b], check=True)
        target = rng.choice(["summary.json", "summary.csv", "trial_0000/metrics.json"])
        path = os.path.join(b, target)
        with open(path, "rb") as f:
            data = f.read()
        with open(path, "wb") as f:
            f.write(data[:rng.randrange(len(data))])
        rc, err = run([canopy, "report", b])
        if rc not in (0, 2) or "Traceback" in err:
            fail("report of %s (truncated %s) exited %d: %s" % (b, target, rc, err.strip()[:300]))
    return refused


def main():
    canopy = os.path.realpath(sys.argv[1])
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 120
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
    work = tempfile.mkdtemp(prefix="canopy_fuzz.")
    rc, err = run([canopy, "run", "step", "--out", os.path.join(work, "seed")])
    if rc != 0:
        fail("the seed run failed: " + err)
    with open(os.path.join(work, "seed", "scenario.yaml")) as f:
        reference = f.read().splitlines()
    set_key(reference, "time_limit_s", "0.3")
    set_key(reference, "topdown", "false")
    formation = list(reference)
    set_key(formation, "generator", "forest")
    set_key(formation, "mode", "formation")
    seeds = [reference, formation]
    refused = ran = 0
    for k in range(count):
        lines, what = mutate(seeds[k % 2], rng)
        path = os.path.join(work, "mutant_%03d.yaml" % k)
        with open(path, "w", encoding="utf-8", errors="surrogateescape") as f:
            f.write("\n".join(lines) + "\n")
        rc, err = run([canopy, "validate", path])
        if rc == 2:
            if not re.search(re.escape(path) + r":\d+:", err):
                fail("%s: %s: exit 2 without file:line: %s" % (path, what, err.strip()[:300]))
            refused += 1
            continue
        if rc != 0:
            fail("%s: %s: validate exited %d: %s" % (path, what, rc, err.strip()[:300]))
        out = os.path.join(work, "run_%03d" % k)
        rc, err = run([canopy, "run", path, "--out", out])
        if rc != 0:
            fail("%s: %s: validated, but run exited %d: %s" % (path, what, rc, err.strip()[:300]))
        bad = finite_outputs(out)
        if bad:
            fail("%s: %s: %s" % (path, what, bad))
        ran += 1
    damaged = fuzz_run_directories(canopy, work, os.path.join(work, "seed"), rng)
    subprocess.run(["rm", "-rf", work])
    print("scenario_fuzz: %d mutants, %d refused with file:line, %d ran to finite outputs; "
          "%d damaged run directories refused by render and report" % (count, refused, ran,
                                                                       damaged))


if __name__ == "__main__":
    main()
