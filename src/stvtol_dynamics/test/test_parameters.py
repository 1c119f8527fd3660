"""Vehicle parameter file: defaults as docs/design.md §5, validation errors name key/value/range."""

from pathlib import Path

import pytest
import yaml

from stvtol_dynamics.parameters import (
    PARAMETER_RULES,
    SOURCES,
    VehicleParameterError,
    default_vehicle_file,
    load_vehicle_parameters,
)


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "vehicle.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def default_data() -> dict:
    return yaml.safe_load(default_vehicle_file().read_text())


def test_defaults_are_design_values(default_data):
    p = load_vehicle_parameters()
    assert p.mass == 0.359 and p.propeller_diameter == 0.2032
    assert (p.inertia_xx, p.inertia_yy, p.inertia_zz) == (2.2e-3, 1.6e-3, 3.4e-3)
    assert p.max_thrust_per_unit == 3.0 and p.thrust_arm == 0.10
    assert p.broadside_drag_coefficient == 1.5 and p.static_margin == 0.10
    # paper vs assumed marked as docs/design.md says: mass and propeller from the paper.
    assert default_data["mass"]["source"] == "paper"
    assert default_data["propeller_diameter"]["source"] == "paper"
    assert default_data["inertia_yy"]["source"] == "assumed"
    assert set(default_data) == set(PARAMETER_RULES)
    assert {entry["source"] for entry in default_data.values()} <= set(SOURCES)


def test_the_sigmoid_stall_model_parameters_are_gone(tmp_path, default_data):
    """One aerodynamic model (φ-theory): a file still carrying the stall blend is refused."""
    default_data["stall_angle"] = {"value": 0.26, "unit": "rad", "source": "assumed"}
    with pytest.raises(VehicleParameterError, match=r"unknown parameter\(s\) \['stall_angle'\]"):
        load_vehicle_parameters(_write(tmp_path, default_data))


def test_lustosa_2019_is_an_accepted_source(tmp_path, default_data):
    default_data["broadside_drag_coefficient"]["source"] = "Lustosa 2019"
    assert load_vehicle_parameters(_write(tmp_path, default_data)).broadside_drag_coefficient == 1.5


@pytest.mark.parametrize(
    "key, entry, fragment",
    [
        ("mass", {"value": -1.0, "unit": "kg", "source": "paper"}, "'mass' = -1.0 is outside"),
        ("mass", {"value": 0.359, "unit": "g", "source": "paper"}, "unit 'g', expected 'kg'"),
        ("mass", {"value": "heavy", "unit": "kg", "source": "paper"}, "is not a number"),
        ("mass", {"value": 0.359, "unit": "kg", "source": "guess"}, "source 'guess'"),
        ("wing_area", {"value": float("nan"), "unit": "m^2", "source": "assumed"}, "wing_area"),
        ("broadside_drag_coefficient", {"value": 9.0, "unit": "1", "source": "assumed"},
         "'broadside_drag_coefficient' = 9.0 is outside the allowed range [0.1, 8.0]"),
        ("static_margin", {"value": 0.1, "unit": "m", "source": "assumed"},
         "unit 'm', expected '1'"),
        ("mass", 0.359, "must be a mapping"),
    ],
)
def test_bad_value_is_refused_with_key_value_and_rule(tmp_path, default_data, key, entry,
                                                      fragment):
    default_data[key] = entry
    path = _write(tmp_path, default_data)
    with pytest.raises(VehicleParameterError, match=None) as error:
        load_vehicle_parameters(path)
    assert fragment in str(error.value)
    assert str(path) in str(error.value)


def test_range_is_named_in_the_error(tmp_path, default_data):
    default_data["servo_max_rate"]["value"] = 0.0
    with pytest.raises(VehicleParameterError, match=r"\[0\.01, 100\.0\] rad/s"):
        load_vehicle_parameters(_write(tmp_path, default_data))


def test_unknown_and_missing_keys(tmp_path, default_data):
    default_data["masss"] = default_data.pop("mass")
    with pytest.raises(VehicleParameterError, match=r"unknown parameter\(s\) \['masss'\]"):
        load_vehicle_parameters(_write(tmp_path, default_data))
    del default_data["masss"]
    with pytest.raises(VehicleParameterError, match=r"missing parameter\(s\) \['mass'\]"):
        load_vehicle_parameters(_write(tmp_path, default_data))


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(VehicleParameterError, match="cannot read vehicle file"):
        load_vehicle_parameters(tmp_path / "absent.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("mass: [unclosed")
    with pytest.raises(VehicleParameterError, match="not valid YAML"):
        load_vehicle_parameters(bad)
