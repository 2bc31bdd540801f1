"""The stepped simulation: states, units and user controllers, against physics."""
import math

import numpy as np
import pytest

import canopy

G = 9.81


@pytest.fixture
def hover():
    s = canopy.Scenario.builtin("hover")
    d = s.to_dict()
    d["mission"]["time_limit_s"] = 4.0
    return canopy.Scenario.from_dict(d)


def test_states_have_the_documented_shapes_and_units(hover):
    sim = canopy.Simulation(hover)
    n = sim.num_uavs
    x = sim.states()
    assert x.shape == (n, 13) and x.dtype == np.float64 and x.flags["C_CONTIGUOUS"]
    assert np.allclose(np.linalg.norm(x[:, 6:10], axis=1), 1.0, atol=1e-12)
    assert sim.rotor_speeds().shape == (n, 4)
    assert sim.references().shape == (n, 10)
    assert sim.crashed().shape == (n,) and not sim.crashed().any()
    t0 = sim.time
    assert sim.step(25) == 25
    assert sim.time == pytest.approx(t0 + 25 * sim.control_period, abs=1e-9)


def test_velocity_is_the_rate_of_change_of_position():
    sim = canopy.Simulation(canopy.Scenario.builtin("figure_eight"))
    sim.step(500)
    x0, t0 = sim.states(), sim.time
    sim.step(1)
    x1, t1 = sim.states(), sim.time
    v_mid = 0.5 * (x0[:, 3:6] + x1[:, 3:6])
    assert np.allclose((x1[:, :3] - x0[:, :3]) / (t1 - t0), v_mid, atol=1e-3)
    assert np.linalg.norm(x1[:, 3:6], axis=1).max() > 0.3  # it does move


def test_a_user_rotor_speed_controller_hovers_at_the_analytic_speed(hover):
    sim = canopy.Simulation(hover)
    v = sim.vehicle()
    w_hover = math.sqrt(v["mass"] * G / (4.0 * v["kf"]))
    assert v["hover_speed"] == pytest.approx(w_hover, rel=1e-12)
    start = sim.states()[0].copy()
    sim.set_control(0, "rotor_speeds")
    while not sim.done:
        sim.command_rotor_speeds(0, [w_hover] * 4)
        sim.step(1)
    end = sim.states()[0]
    assert np.linalg.norm(end[:3] - start[:3]) < 0.01
    assert np.linalg.norm(end[3:6]) < 0.01
    assert np.allclose(sim.rotor_speeds()[0], w_hover, rtol=1e-6)


def test_a_user_rotor_speed_controller_climbs_when_it_spins_faster(hover):
    sim = canopy.Simulation(hover)
    v = sim.vehicle()
    w = 1.05 * v["hover_speed"]  # 10 % more thrust: about 0.98 m/s^2 up, after the motor lag
    z0 = sim.states()[0, 2]
    sim.set_control(0, "rotor_speeds")
    sim.command_rotor_speeds(0, [w] * 4)
    sim.step(int(round(1.0 / sim.control_period)))
    a_up = (1.05 ** 2 - 1.0) * G
    dz = sim.states()[0, 2] - z0
    assert 0.4 * a_up < dz < 0.5 * a_up  # 0.5 a t^2 at t = 1 s, less the lag's share


def test_thrust_and_body_rates_hold_a_hover_and_references_move_a_uav(hover):
    sim = canopy.Simulation(hover)
    v = sim.vehicle()
    start = sim.states().copy()
    sim.set_control(0, "thrust_body_rates")
    sim.command_thrust_body_rates(0, v["mass"] * G, [0.0, 0.0, 0.0])
    sim.set_control(1, "reference")
    sim.command_reference(1, start[1, :3] + [1.0, 0.0, 0.0])
    sim.run()
    end = sim.states()
    assert np.linalg.norm(end[0, :3] - start[0, :3]) < 0.01
    assert np.linalg.norm(end[1, :3] - (start[1, :3] + [1.0, 0.0, 0.0])) < 0.02
    assert not sim.crashed().any()


def test_bad_controls_and_commands_are_input_errors(hover):
    sim = canopy.Simulation(hover)
    with pytest.raises(canopy.InputError):
        sim.set_control(0, "joystick")
    with pytest.raises(canopy.InputError):
        sim.set_control(99, "rotor_speeds")
    with pytest.raises(canopy.InputError):
        sim.command_rotor_speeds(0, [float("nan")] * 4)
    with pytest.raises(canopy.InputError):
        sim.step(-1)


def test_a_formation_trial_exposes_plans_and_metrics_so_far():
    sim = canopy.Simulation(canopy.Scenario.builtin("forest_diamond"), seed=1)
    sim.step(int(round(3.0 / sim.control_period)))
    plan = sim.plan(0, horizon_s=2.0, dt=0.1)
    assert plan.shape == (21, 5)
    assert np.all(np.diff(plan[:, 0]) > 0)
    speed = np.linalg.norm(np.diff(plan[:, 1:4], axis=0), axis=1) / 0.1
    assert speed.max() < 3.0  # within the planner's speed limit, with margin
    m = sim.metrics()
    assert m["sim_time_s"] == pytest.approx(sim.time, abs=1e-9)
    assert m["success"] is False  # not arrived yet
    world = sim.world()
    assert world.trees.shape[1] == 4 and (world.trees[:, 2] > 0).all()
    assert np.linalg.norm(world.goal - world.start) > 10.0
