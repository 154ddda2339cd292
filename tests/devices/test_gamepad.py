"""The virtual SDL joystick drives the real gamepad input path (events, mapping, hot-plug)."""

import numpy as np
import pytest

from mpteleop.devices import (
    AxisMap,
    GamepadOperator,
    JoyMapping,
    KeyboardOperator,
    VirtualJoystick,
    open_device,
)

MAP = JoyMapping({"omega": AxisMap(0, 1.0, True, 0.1)}, enable_button=None)


def test_axis_motion_reaches_the_reading(sdl):
    with VirtualJoystick(n_axes=4, n_buttons=8) as vj:
        pad = GamepadOperator(("omega",), MAP)
        assert pad.connected
        vj.set_axis(0, 0.55)
        r = pad.act(0.0, None)
        # SDL int16 scale: 0.55 → 18022/32768; dead zone 0.1 rescaled, inverted
        x = round(0.55 * 32767) / 32768
        assert r == pytest.approx([-(x - 0.1) / 0.9], abs=1e-6)
        assert pad.events["axis"] >= 1
        vj.set_axis(0, 0.05)  # inside the dead zone
        assert pad.act(0.1, None) == pytest.approx([0.0])
        pad.close()
        pad.close()


def test_enable_button_is_a_dead_man_switch(sdl):
    mapping = JoyMapping({"omega": AxisMap(0, deadzone=0.0)}, enable_button=2)
    with VirtualJoystick(4, 8) as vj:
        pad = GamepadOperator(("omega",), mapping)
        vj.set_axis(0, -0.5)
        assert pad.act(0.0, None) is None
        assert "hold button 2" in pad.status.message
        vj.set_button(2, True)
        r = pad.act(0.1, None)
        assert r is not None and r[0] == pytest.approx(-0.5, abs=1e-3)
        assert pad.events["button"] >= 1
        vj.set_button(2, False)
        assert pad.act(0.2, None) is None


def test_unplug_gives_no_device_and_replug_resumes(sdl):
    vj = VirtualJoystick(4, 8).plug()
    pad = GamepadOperator(("omega",), MAP)
    vj.set_axis(0, -1.0)
    assert pad.act(0.0, None) == pytest.approx([1.0], abs=1e-3)
    vj.unplug()
    assert pad.act(0.1, None) is None
    st = pad.status
    assert not st.connected and "no device" in st.message
    assert pad.events["removed"] == 1
    vj.plug()
    vj.set_axis(0, 1.0)
    r = pad.act(0.2, None)
    assert pad.connected and pad.events["added"] >= 1
    assert r == pytest.approx([-1.0], abs=1e-3)
    vj.close()
    vj.close()


def test_replugged_device_without_the_axis_reports_the_mapping_error(sdl):
    mapping = JoyMapping({"omega": AxisMap(3)})
    pad = GamepadOperator(("omega",), mapping)
    assert not pad.connected
    with VirtualJoystick(n_axes=2, n_buttons=1):
        assert pad.act(0.0, None) is None
        msg = pad.status.message
        assert "axis 3" in msg and "2 axes" in msg


def test_other_thread_reads_latest_poll(sdl):
    import threading

    with VirtualJoystick(4, 8) as vj:
        pad = GamepadOperator(("omega",), MAP)
        vj.set_axis(0, -1.0)
        pad.poll()
        out = []
        th = threading.Thread(target=lambda: out.append(pad.act(0.0, None)))
        th.start()
        th.join()
        assert out[0] == pytest.approx([1.0], abs=1e-3)


def test_open_device_falls_back_to_keyboard_without_gamepad(sdl):
    assert sdl.joystick.get_count() == 0
    dev, message = open_device(("omega",))
    assert isinstance(dev, KeyboardOperator)
    assert "no gamepad" in message and "keyboard" in message
    with VirtualJoystick(4, 8):
        dev, message = open_device(("omega",))
        assert isinstance(dev, GamepadOperator) and dev.connected


def test_keyboard_keys_as_data(sdl):
    kb = KeyboardOperator(("omega",), {"left": ("omega", 0.5), "right": ("omega", -0.5)})
    assert kb.act(0.0) == pytest.approx([0.0])
    sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=sdl.K_LEFT, mod=0))
    assert kb.act(0.1) == pytest.approx([0.5])
    sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=sdl.K_RIGHT, mod=0))
    assert kb.act(0.2) == pytest.approx([0.0])
    sdl.event.post(sdl.event.Event(sdl.KEYUP, key=sdl.K_LEFT, mod=0))
    np.testing.assert_allclose(kb.act(0.3), [-0.5])


def test_keyboard_bad_keymap(sdl):
    from mpteleop.devices import DeviceError

    with pytest.raises(DeviceError, match="unknown key name"):
        KeyboardOperator(("omega",), {"nokey": ("omega", 0.5)})
    with pytest.raises(DeviceError, match="no key drives v_z"):
        KeyboardOperator(("omega", "v_z"), {"left": ("omega", 0.5)})
