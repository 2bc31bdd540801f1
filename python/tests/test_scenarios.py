"""Scenarios from Python go through the same strict schema as files."""
import pytest

import canopy


def test_builtins_load_and_name_themselves():
    names = canopy.builtin_names()
    assert "forest_diamond" in names and "hover" in names
    s = canopy.Scenario.builtin("forest_diamond")
    assert s.name == "forest_diamond"
    assert s.num_uavs == 4


def test_an_unknown_builtin_is_an_input_error_listing_the_names():
    with pytest.raises(canopy.InputError, match="forest_diamond"):
        canopy.Scenario.builtin("no_such_scenario")


def test_a_file_loads_and_its_errors_carry_file_line_and_key(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("name: mine\nmission: {mode: reference, num_uavs: 2}\n")
    assert canopy.Scenario.load(str(good)).num_uavs == 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\ncamera:\n  fov_deg: 500\n")
    with pytest.raises(canopy.ScenarioError) as err:
        canopy.Scenario.load(str(bad))
    assert err.value.file == str(bad)
    assert err.value.line == 3
    assert err.value.key == "camera.fov_deg"
    assert isinstance(err.value, canopy.InputError) and isinstance(err.value, ValueError)


def test_unknown_keys_in_a_dict_are_refused_with_their_line():
    with pytest.raises(canopy.ScenarioError) as err:
        canopy.Scenario.from_dict({"name": "x", "camera": {"fov_degrees": 60}})
    assert err.value.file == "<dict>"
    assert "fov_degrees" in err.value.key
    assert err.value.line > 1
    with pytest.raises(canopy.InputError):
        canopy.Scenario.from_dict(["not", "a", "dict"])


def test_to_dict_and_from_dict_round_trip_exactly():
    s = canopy.Scenario.builtin("forest_triangle")
    d = s.to_dict()
    assert d["name"] == "forest_triangle"
    assert d["formation"]["shape"] == "triangle"
    again = canopy.Scenario.from_dict(d)
    assert again.to_yaml() == s.to_yaml()
    d["camera"]["fov_deg"] = 75.0
    assert canopy.Scenario.from_dict(d).to_dict()["camera"]["fov_deg"] == 75.0


def test_seed_is_writable_and_copies_are_independent():
    s = canopy.Scenario.builtin("hover")
    before = s.seed
    c = s.copy()
    c.seed = before + 41
    assert c.seed == before + 41
    assert s.seed == before
    with pytest.raises(TypeError):
        c.seed = -1  # seeds are unsigned 64-bit
