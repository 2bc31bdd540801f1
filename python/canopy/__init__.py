"""Canopy from Python: scenarios, whole trials, and a simulation stepped by hand.

    import canopy
    trial = canopy.run(canopy.Scenario.builtin("forest_diamond"), seed=5)
    print(trial.metrics["success"], trial.trajectory["px"][:5])

Units are SI (m, s, rad, N, rad/s); positions and velocities are in the world frame W (ENU, z
up), body rates in the body frame B, quaternions (w, x, y, z) rotate B to W. See docs/python.md.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from ._canopy import InputError, Scenario, ScenarioError, builtin_names
from . import _canopy

__all__ = [
    "InputError", "Scenario", "ScenarioError", "Simulation", "Trial", "World", "builtin_names",
    "generate_world", "render", "run",
]

# Columns of Simulation.states().
STATE_COLUMNS = ("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz")


def _scenario_from_dict(d: dict, source: str = "<dict>") -> Scenario:
    """A scenario from a dict with the YAML file's keys, through the same strict schema."""
    if not isinstance(d, dict):
        raise InputError(f"{source}: a scenario is a dict, not {type(d).__name__}")
    # JSON is YAML; one key per line, so an error's line points at its key.
    return Scenario.from_yaml(json.dumps(d, indent=1, allow_nan=False), source)


def _scenario_to_dict(self: Scenario) -> dict:
    """The resolved scenario (every key, defaults filled in) as a dict."""
    import yaml  # Debian's python3-yaml

    return yaml.safe_load(self.to_yaml())


Scenario.from_dict = staticmethod(_scenario_from_dict)
Scenario.to_dict = _scenario_to_dict
Scenario.__repr__ = lambda self: f"<canopy.Scenario {self.name!r}, seed {self.seed}>"


@dataclass
class World:
    """A world: trees as rows (x, y, radius, height), boxes as rows (cx, cy, cz, hx, hy, hz,
    yaw), the ground height, the operating area, and the start and goal of its mission (m)."""

    name: str
    trees: np.ndarray
    boxes: np.ndarray
    ground_z: float
    bounds_min: np.ndarray
    bounds_max: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    json: str = field(repr=False)

    @staticmethod
    def _from(d: dict) -> "World":
        return World(d["name"], d["trees"], d["boxes"], d["ground_z"], d["bounds_min"],
                     d["bounds_max"], d["start"], d["goal"], d["json"])


def _trajectory(csv_text: str) -> np.ndarray:
    """trajectory.csv as a structured array, one field per column (float64)."""
    names, table = _canopy._csv_to_array(csv_text)
    dtype = np.dtype([(n, np.float64) for n in names])
    return np.ascontiguousarray(table).view(dtype).reshape(-1)


def _events(csv_text: str) -> np.ndarray:
    """events.csv as a structured array: t (s), type, agent, other (-1: none), detail."""
    rows = []
    for line in csv_text.splitlines()[1:]:
        if not line:
            continue
        t, kind, agent, other, detail = line.split(",", 4)
        rows.append((float(t), kind, int(agent), int(other), detail))
    width = max([len(r[4]) for r in rows] + [1])
    dtype = [("t", "f8"), ("type", "U16"), ("agent", "i4"), ("other", "i4"), ("detail", f"U{width}")]
    return np.array(rows, dtype=dtype)


@dataclass
class Trial:
    """One finished trial: its figures (metrics.json as a dict), its record (trajectory.csv as a
    structured array, events.csv likewise), its world, and the texts of its run directory."""

    metrics: dict
    trajectory: np.ndarray
    events: np.ndarray
    world: World
    trajectory_csv: str = field(repr=False)
    events_csv: str = field(repr=False)
    out: Optional[str] = None

    def uav(self, i: int) -> np.ndarray:
        """The trajectory rows of UAV i."""
        return self.trajectory[self.trajectory["agent"] == i]


def run(scenario: Scenario, seed: Optional[int] = None, out: Optional[str] = None) -> Trial:
    """Runs one trial as `canopy run` does (bit-identical logs). With `out`, also writes the run
    directory there (replacing an earlier run directory, never other files)."""
    if out is None:
        d = _canopy._run_whole(scenario, seed)
        return Trial(json.loads(d["metrics_json"]), _trajectory(d["trajectory_csv"]),
                     _events(d["events_csv"]), World._from(d["world"]), d["trajectory_csv"],
                     d["events_csv"])
    _canopy._run_to_directory(scenario, seed, os.fspath(out))

    def read(name):
        with open(os.path.join(out, name), encoding="utf-8") as f:
            return f.read()

    traj, events, world_json = read("trajectory.csv"), read("events.csv"), read("world.json")
    world = World._from(_canopy._world_from_json(world_json, os.path.join(out, "world.json")))
    resolved = Scenario.load(os.path.join(out, "scenario.yaml"))
    import yaml

    spec = yaml.safe_load(resolved.to_yaml())
    world.start, world.goal = np.array(spec["start"], float), np.array(spec["goal"], float)
    return Trial(json.loads(read("metrics.json")), _trajectory(traj), _events(events), world,
                 traj, events, os.fspath(out))


class Simulation:
    """A trial stepped by hand. `step(n)` advances n control ticks (`control_period` s each);
    `states()` is (N, 13): position, velocity, quaternion (w, x, y, z), body rates.

    A user's controller can drive any UAV instead of its SE(3) controller: `set_control(i,
    "rotor_speeds" | "thrust_body_rates" | "reference" | "autopilot")`, then the matching
    `command_*` each tick (a command is held until replaced). The mission and the onboard
    stacks run on unchanged, so the other UAVs fly exactly as without it.
    """

    def __init__(self, scenario: Scenario, seed: Optional[int] = None):
        self._sim = _canopy._Simulation(scenario, seed)

    def step(self, n: int = 1) -> int:
        """Advances n control ticks, fewer when the trial ends; returns how many it took."""
        return self._sim.step(n)

    def run(self) -> None:
        """Runs to the end of the trial."""
        self._sim.run()

    @property
    def time(self) -> float:
        """Sim time, s."""
        return self._sim.time

    @property
    def done(self) -> bool:
        return self._sim.done

    @property
    def num_uavs(self) -> int:
        return self._sim.num_uavs

    @property
    def control_period(self) -> float:
        """Sim time of one control tick, s (rates.control_hz)."""
        return self._sim.control_period

    def states(self) -> np.ndarray:
        """(N, 13): p (m), v (m/s), q_WB (w, x, y, z), body rates w_B (rad/s)."""
        return self._sim.states()

    def rotor_speeds(self) -> np.ndarray:
        """(N, 4) rotor speeds, rad/s."""
        return self._sim.rotor_speeds()

    def references(self) -> np.ndarray:
        """(N, 10): the reference each UAV's controller tracks, p, v, a (W) and yaw (rad)."""
        return self._sim.references()

    def crashed(self) -> np.ndarray:
        return np.array(self._sim.crashed(), dtype=bool)

    def arrived(self) -> np.ndarray:
        return np.array(self._sim.arrived(), dtype=bool)

    def plan(self, uav: int, horizon_s: float = 6.0, dt: float = 0.1) -> np.ndarray:
        """UAV `uav`'s adopted plan and yaw schedule from now on: rows (t, x, y, z, yaw); empty
        for missions without an onboard planner."""
        return self._sim.plan(uav, horizon_s, dt)

    def set_control(self, uav: int, control: str) -> None:
        self._sim.set_control(uav, control)

    def command_rotor_speeds(self, uav: int, speeds) -> None:
        """Rotor speed commands, rad/s (4,); the motor lag applies."""
        self._sim.command_rotor_speeds(uav, np.asarray(speeds, dtype=float))

    def command_thrust_body_rates(self, uav: int, thrust: float, body_rates) -> None:
        """Collective thrust (N) and body rates (rad/s, (3,) in B)."""
        self._sim.command_thrust_body_rates(uav, float(thrust), np.asarray(body_rates, float))

    def command_reference(self, uav: int, p, v=(0, 0, 0), a=(0, 0, 0), yaw: float = 0.0,
                          yaw_rate: float = 0.0) -> None:
        """A reference for the SE(3) controller instead of the mission's (W, m, m/s, m/s^2)."""
        self._sim.command_reference(uav, np.asarray(p, float), np.asarray(v, float),
                                    np.asarray(a, float), float(yaw), float(yaw_rate))

    def vehicle(self) -> dict:
        """The airframe: mass (kg), inertia (kg m^2, (3,)), kf (N/(rad/s)^2), km (N m/(rad/s)^2),
        hover_speed, min_speed, max_speed (rad/s), motor_time_constant (s), max_thrust (N)."""
        return self._sim.vehicle()

    def metrics(self) -> dict:
        """The figures of the trial so far (metrics.json)."""
        return json.loads(self._sim.metrics_json())

    def trajectory(self) -> np.ndarray:
        """The record so far, as Trial.trajectory."""
        return _trajectory(self._sim.trajectory_csv())

    def events(self) -> np.ndarray:
        return _events(self._sim.events_csv())

    def world(self) -> World:
        return World._from(self._sim.world())


def generate_world(scenario: Any, seed: Optional[int] = None) -> World:
    """The world a scenario flies in. `scenario`: a Scenario, or a dict of the scenario file's
    `world` section (for example {"generator": "forest", "forest": {"num_trees": 60}})."""
    if isinstance(scenario, dict):
        scenario = Scenario.from_dict({"name": "world", "world": scenario})
    if seed is not None:
        scenario = scenario.copy()
        scenario.seed = seed
    return World._from(_canopy._generate_world(scenario))


def render(run_dir: str, view: str = "chase", out: Optional[str] = None, at: float = -1.0) -> str:
    """Renders a run directory's logs (headless EGL) into a video, or a PNG when `out` ends in
    .png (the frame at `at` s, default mid-flight). Returns the output path."""
    if out is None:
        out = os.path.join(run_dir, f"render_{view}.mp4")
    _canopy._render(os.fspath(run_dir), view, os.fspath(out), float(at))
    return os.fspath(out)
