"""Worlds from a seed, and headless rendering of a run directory."""
import numpy as np
import pytest

import canopy


def test_generate_world_follows_the_forest_parameters_and_the_seed():
    params = {"generator": "forest",
              "forest": {"num_trees": 60, "min_diameter": 0.3, "max_diameter": 0.6}}
    a = canopy.generate_world(params, seed=3)
    b = canopy.generate_world(params, seed=3)
    c = canopy.generate_world(params, seed=4)
    assert a.trees.shape == (60, 4)
    assert np.array_equal(a.trees, b.trees)
    assert not np.array_equal(a.trees, c.trees)
    assert (a.trees[:, 2] >= 0.15 - 1e-12).all() and (a.trees[:, 2] <= 0.3 + 1e-12).all()
    with pytest.raises(canopy.ScenarioError):
        canopy.generate_world({"generator": "forest", "forest": {"num_trees": 5000}})


def test_render_writes_a_png_of_a_run(tmp_path):
    out = tmp_path / "run"
    canopy.run(canopy.Scenario.builtin("hover"), out=str(out))
    png = canopy.render(str(out), view="top", out=str(out / "frame.png"))
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    # In the run's manifest: the next run into the same directory replaces it with the rest.
    canopy.run(canopy.Scenario.builtin("hover"), out=str(out))
    assert not (out / "frame.png").exists()
    with pytest.raises(canopy.InputError):
        canopy.render(str(out), view="sideways", out=str(out / "x.png"))
