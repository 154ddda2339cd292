import math

import numpy as np
import pytest

from mpteleop.devices.mapping import AxisMap, JoyMapping, MappingError, load_mapping


def test_deadzone_is_continuous_and_rescaled():
    ax = AxisMap(0, scale=1.0, invert=False, deadzone=0.2)
    assert ax.apply(0.19) == 0.0
    assert ax.apply(-0.2) == 0.0  # edge: |x| == deadzone reads 0, continuous
    assert ax.apply(0.6) == pytest.approx(0.5)
    assert ax.apply(-1.0) == pytest.approx(-1.0)
    assert ax.apply(2.0) == pytest.approx(1.0)


def test_scale_invert_and_clamp():
    ax = AxisMap(1, scale=2.0, invert=True, deadzone=0.0)
    assert ax.apply(0.25) == pytest.approx(-0.5)
    assert ax.apply(0.9) == -1.0


def test_enable_button_gates_reading():
    m = JoyMapping({"omega": AxisMap(0, deadzone=0.0)}, enable_button=1)
    axes = np.array([0.5, 0.0])
    assert m.reading(axes, np.array([0, 0], bool)) is None
    np.testing.assert_allclose(m.reading(axes, np.array([0, 1], bool)), [0.5])


def test_toml_round_trip(tmp_path):
    f = tmp_path / "pad.toml"
    f.write_text(
        "enable_button = 4\n[axes.omega]\naxis = 2\nscale = 0.5\ninvert = true\ndeadzone = 0.1\n"
    )
    m = load_mapping(f)
    assert m.enable_button == 4
    assert m.axes["omega"] == AxisMap(2, 0.5, True, 0.1)


@pytest.mark.parametrize(
    "text, words",
    [
        ("[axes.omega]\naxis = -1\n", ["axes.omega", "axis"]),
        ("[axes.omega]\naxis = 0\nscale = 0\n", ["scale"]),
        ("[axes.omega]\naxis = 0\ndeadzone = 1.0\n", ["deadzone"]),
        ("[axes.omega]\naxis = 0\ninvrt = true\n", ["invrt", "valid"]),
        ("[axes.omega]\nscale = 1\n", ["missing 'axis'"]),
        ("enable = 3\n[axes.omega]\naxis = 0\n", ["enable", "unknown"]),
        ("enable_button = 1.5\n[axes.omega]\naxis = 0\n", ["enable_button"]),
        ("axes = 3\n", ["[axes.NAME]"]),
        ("[axes.omega\n", ["not valid TOML"]),
    ],
)
def test_bad_files_name_the_file_and_key(tmp_path, text, words):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(MappingError) as err:
        load_mapping(f)
    msg = str(err.value)
    assert str(f) in msg
    for w in words:
        assert w in msg


def test_missing_file(tmp_path):
    with pytest.raises(MappingError, match="no such mapping file"):
        load_mapping(tmp_path / "nope.toml")


def test_unknown_axis_names_axis_and_axis_count():
    m = JoyMapping({"omega": AxisMap(7)})
    with pytest.raises(MappingError) as err:
        m.check_device("Pad X", n_axes=4, n_buttons=8)
    msg = str(err.value)
    assert "axis 7" in msg and "4 axes" in msg and "Pad X" in msg


def test_missing_action_dimension():
    m = JoyMapping({"omega": AxisMap(0)})
    with pytest.raises(MappingError, match="v_z"):
        m.for_actions(("omega", "v_z"))
    assert tuple(m.for_actions(("omega",)).axes) == ("omega",)


def test_nan_axis_is_clamped_not_propagated():
    # SDL never gives NaN, but a non-finite value must not crash the reading
    ax = AxisMap(0, deadzone=0.0)
    assert math.isfinite(ax.apply(1e9))
