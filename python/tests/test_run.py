"""Whole trials from Python are the CLI's trials, byte for byte."""
import json
import threading

import numpy as np

import canopy
from conftest import run_cli

WALL = ("timing_ms", "wall_time_s", "real_time_factor")


def without_wall_time(metrics):
    return {k: v for k, v in metrics.items() if k not in WALL}


def test_run_is_bit_identical_to_the_cli(canopy_exe, tmp_path):
    out = tmp_path / "cli"
    cli = run_cli(canopy_exe, "run", "forest_diamond", "--seed", "5", "--out", str(out))
    assert cli.returncode == 0, cli.stderr
    trial = canopy.run(canopy.Scenario.builtin("forest_diamond"), seed=5)
    assert trial.trajectory_csv == (out / "trajectory.csv").read_text()
    assert trial.events_csv == (out / "events.csv").read_text()
    cli_metrics = json.loads((out / "metrics.json").read_text())
    assert without_wall_time(trial.metrics) == without_wall_time(cli_metrics)
    assert trial.metrics["success"] is True
    # The record as arrays: one row per UAV and record instant, the CSV's columns.
    assert trial.trajectory.dtype.names[:3] == ("t", "agent", "px")
    assert len(trial.trajectory) == len(trial.trajectory_csv.splitlines()) - 1
    uav0 = trial.uav(0)
    assert np.all(np.diff(uav0["t"]) > 0)
    assert set(np.unique(trial.trajectory["agent"])) == {0, 1, 2, 3}
    assert "adopt" in set(trial.events["type"])
    assert trial.world.trees.shape[1] == 4 and len(trial.world.trees) > 100


def test_run_with_out_writes_the_cli_run_directory(canopy_exe, tmp_path):
    scenario = canopy.Scenario.builtin("figure_eight")
    trial = canopy.run(scenario, seed=2, out=str(tmp_path / "py"))
    cli = run_cli(canopy_exe, "run", "figure_eight", "--seed", "2", "--out", str(tmp_path / "cli"))
    assert cli.returncode == 0, cli.stderr
    for name in ("trajectory.csv", "events.csv", "scenario.yaml", "world.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert trial.out == str(tmp_path / "py")
    assert trial.trajectory_csv == (tmp_path / "cli" / "trajectory.csv").read_text()


def test_stepping_to_the_end_is_the_whole_run():
    scenario = canopy.Scenario.builtin("figure_eight")
    sim = canopy.Simulation(scenario, seed=3)
    while not sim.done:
        sim.step(7)
    whole = canopy.run(scenario, seed=3)
    assert sim._sim.trajectory_csv() == whole.trajectory_csv
    assert sim._sim.events_csv() == whole.events_csv
    assert without_wall_time(sim.metrics()) == without_wall_time(whole.metrics)


def test_the_gil_is_released_while_a_trial_runs():
    scenario = canopy.Scenario.builtin("figure_eight")
    worker = threading.Thread(target=canopy.run, args=(scenario,))
    count = 0
    worker.start()
    while worker.is_alive():
        count += 1
    worker.join()
    # With the GIL held for the whole trial this loop would barely run (a few switch intervals).
    assert count > 10000
