"""Stepping overhead from Python: 4 UAVs, dynamics and controllers only (the hover mission in an
empty world: no planner, no cameras, no trees), 1 kHz physics, a trivial Python policy called at
about 48 Hz.

    PYTHONPATH=build/release/python /usr/bin/python3 python/bench/stepping.py [--seconds 60]
        [--world empty|forest]

Prints the real-time factor of each policy kind and of the same trial without Python
(canopy.run), medians of --repeats runs.
"""
import argparse
import statistics
import time

import canopy


def scenario(seconds, world):
    d = canopy.Scenario.builtin("hover").to_dict()
    d["mission"]["num_uavs"] = 4
    d["mission"]["time_limit_s"] = seconds
    d["rates"]["physics_hz"] = 1000.0
    # "empty": a ground plane only, as gym-pybullet-drones' figure; "forest": hover's 200 trees,
    # which Bullet's broadphase and island passes walk every step.
    d["world"]["generator"] = world
    return canopy.Scenario.from_dict(d)


def stepped(s, control, policy_hz):
    sim = canopy.Simulation(s)
    ticks = max(1, round(1.0 / (policy_hz * sim.control_period)))
    v = sim.vehicle()
    start = sim.states()[:, :3].copy()
    for i in range(sim.num_uavs):
        sim.set_control(i, control)
    wall = time.perf_counter()
    while not sim.done:
        for i in range(sim.num_uavs):  # the trivial policy: hold still
            if control == "rotor_speeds":
                sim.command_rotor_speeds(i, [v["hover_speed"]] * 4)
            elif control == "reference":
                sim.command_reference(i, start[i])
        sim.states()
        sim.step(ticks)
    wall = time.perf_counter() - wall
    return sim.time / wall, 1.0 / (ticks * sim.control_period)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--policy-hz", type=float, default=48.0)
    ap.add_argument("--world", choices=("empty", "forest"), default="empty")
    a = ap.parse_args()
    s = scenario(a.seconds, a.world)
    for control in ("autopilot", "reference", "rotor_speeds"):
        runs = [stepped(s, control, a.policy_hz) for _ in range(a.repeats)]
        rtf = statistics.median(r[0] for r in runs)
        print(f"stepped, {control:13s} policy at {runs[0][1]:.1f} Hz: real-time factor {rtf:8.1f}x")
    whole = []
    for _ in range(a.repeats):
        wall = time.perf_counter()
        canopy.run(s)
        whole.append(a.seconds / (time.perf_counter() - wall))
    print(f"canopy.run (no Python in the loop):             real-time factor "
          f"{statistics.median(whole):8.1f}x")


if __name__ == "__main__":
    main()
