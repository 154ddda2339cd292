import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from mpteleop.actions import table4_space
from mpteleop.primitives import (
    ForwardArcLibrary,
    LibraryConfig,
    MotionState,
    Trajectory,
    advance,
    air_library,
    evaluate,
    forward_arcs,
    ground_library,
)
from mpteleop.primitives.smoothstep import smoothstep, smoothstep_integral

KEYS = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")


def test_smoothstep_closed_forms():
    s = np.linspace(-0.5, 1.5, 2001)
    h = s[1] - s[0]
    for k in range(4):
        num = np.gradient(smoothstep(s, k), h)
        inner = (s > 0.01) & (s < 0.99)
        assert np.allclose(num[inner], smoothstep(s, k + 1)[inner], atol=1e-3 * 10**k)
    for k in (1, 2, 3):  # derivatives 1..3 vanish at the ends: C³
        assert smoothstep(np.array([0.0, 1.0]), k) == pytest.approx([0.0, 0.0])
    assert smoothstep_integral(np.array(1.0)) == pytest.approx(quad(smoothstep, 0, 1)[0])
    assert smoothstep_integral(np.array(2.5)) == pytest.approx(2.0)
    assert np.all(smoothstep(s, 1) >= 0)


def test_forward_arc_matches_eq1():
    v, w, th, T = 0.5, 1.2, 0.3, 1.0
    out = forward_arcs([1.0, 2.0, 0.5], th, np.array([[v, w, 0.1]]), np.array([T]))
    x = out["x"][0, 0]
    assert x[0] == pytest.approx(1.0 + v / w * (np.sin(w * T + th) - np.sin(th)), abs=1e-14)
    assert x[1] == pytest.approx(2.0 + v / w * (np.cos(th) - np.cos(w * T + th)), abs=1e-14)
    assert x[2] == pytest.approx(0.5 + 0.1 * T)
    assert out["yaw"][0, 0] == pytest.approx(th + w * T)


@pytest.mark.parametrize("w", [1e-3, 1e-6, 1e-9, 1e-12, 0.0, -1e-8])
def test_straight_line_limit(w):
    """As ω → 0 the arc is exact: compare with the series v t e^{iθ} Σ (iωt)^k/(k+1)!."""
    times = np.linspace(0, 1, 50)
    th, v = 0.7, 0.5
    out = forward_arcs(np.zeros(3), th, np.array([[v, w, 0.0]]), times)
    x = 1j * w * times
    series = sum(x**k / np.prod(np.arange(1, k + 2)) for k in range(8))
    ref = v * times * np.exp(1j * th) * series
    got = out["x"][0, :, 0] + 1j * out["x"][0, :, 1]
    assert np.all(np.isfinite(got))
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()
    if w == 0.0:
        line = v * times * np.exp(1j * th)
        assert np.abs(got - line).max() <= 1e-15


def test_library_state_transition_matches_quadrature():
    tau = 0.3
    s = MotionState.steady([0.4, -0.5, 0.0], position=[1, -1, 2], yaw=-0.2)
    lib = ForwardArcLibrary(
        table4_space("v_x", "omega", n=5), "ground", config=LibraryConfig(1.0, tau)
    )
    idx = np.array([0, 7, 24])
    out = lib.evaluate(s, idx, np.linspace(0, 1, 9), order=0)
    cmds = lib.commands(idx)
    for k, (vt, wt, _) in enumerate(cmds):
        dv, dw = vt - 0.4, wt + 0.5

        def vel(t, dv=dv):
            return 0.4 + dv * smoothstep(t / tau)

        def yaw(t, dw=dw):
            return -0.2 - 0.5 * t + dw * tau * smoothstep_integral(t / tau)

        for j, t in enumerate(np.linspace(0, 1, 9)):
            kw = dict(epsabs=1e-15, epsrel=1e-13, limit=200, points=[tau] if t > tau else None)
            xr = quad(lambda u, vel=vel, yaw=yaw: vel(u) * np.cos(yaw(u)), 0, t, **kw)[0]
            yr = quad(lambda u, vel=vel, yaw=yaw: vel(u) * np.sin(yaw(u)), 0, t, **kw)[0]
            assert out["x"][k, j, 0] - 1 == pytest.approx(xr, abs=1e-12)
            assert out["x"][k, j, 1] + 1 == pytest.approx(yr, abs=1e-12)


def _fd_check(state, deltas, tau):
    h = 1e-5
    r = np.array([0.05, 0.17, 0.29, 0.31, 0.6, 0.95])
    base = evaluate(state, deltas, r, tau)
    plus = evaluate(state, deltas, r + h, tau)
    minus = evaluate(state, deltas, r - h, tau)
    for lo, hi in zip(KEYS[:-1], KEYS[1:], strict=False):
        fd = (plus[lo] - minus[lo]) / (2 * h)
        scale = 1 + np.abs(base[hi]).max()
        assert np.abs(fd - base[hi]).max() < 2e-4 * scale, (lo, hi)
    fd_yaw = (plus["yaw"] - minus["yaw"]) / (2 * h)
    assert np.allclose(fd_yaw, base["yaw_dot"], atol=1e-7)
    fd_w = (plus["yaw_dot"] - minus["yaw_dot"]) / (2 * h)
    assert np.allclose(fd_w, base["yaw_ddot"], atol=1e-4)


def test_derivatives_match_finite_differences():
    tau = 0.3
    s = MotionState.steady([0.3, 0.5, 0.1], yaw=0.4)
    s = advance(s, 0.0, tau, [0.5, 2.5, -0.2])
    s = advance(s, 0.12, tau, [0.1, -2.0, 0.3])  # two overlapping transitions
    assert s.pending.shape == (2, 4)
    _fd_check(s, np.array([[0.2, 1.0, 0.1], [-0.3, -1.0, 0.0], [0, 0, 0]]), tau)


def _bounds_ok(cmd, lib):
    lo = np.array([g.low for g in lib.space.grids])
    hi = np.array([g.high for g in lib.space.grids])
    sel = cmd[..., [lib._channel_of_dim]][..., 0, :]
    return np.all(sel >= lo - 1e-12) and np.all(sel <= hi + 1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.02, 1.0), st.integers(0, 124)), min_size=1, max_size=12),
    st.floats(0.05, 0.6),
)
def test_concatenation_snap_continuous_and_bounded(steps, tau):
    """Random inputs at random switch times: derivatives up to snap continuous (1e-9
    relative at the switch, plus the rounding of the switch time, which the k-th
    derivative amplifies by 1/τ^k: 1e-12/τ⁴), commanded velocities within the bounds."""
    lib = ForwardArcLibrary(
        table4_space("v_x", "v_z", "omega", n=5), "air", config=LibraryConfig(1.0, tau)
    )
    traj = Trajectory(MotionState.at_rest([0, 0, 1], 0.3), tau)
    t = 0.0
    for gap, idx in steps:
        t_new = t + gap
        old = traj.segments[-1].state
        left = evaluate(old, None, np.array([t_new - old.t]), tau)
        new = traj.switch(t_new, lib.commands(idx)[0], idx)
        right = evaluate(new, None, np.array([0.0]), tau)
        for key in KEYS + ("yaw", "yaw_dot", "yaw_ddot"):
            scale = 1.0 + np.abs(left[key]).max()
            tol = 1e-9 * scale + 1e-12 / tau**4
            assert np.abs(left[key] - right[key]).max() <= tol, key
        t = t_new
    times = np.linspace(0, t + 1.0, 400)
    out = traj.sample(times)
    cmd = out["command"]
    assert np.all(np.abs(cmd[:, 0]) <= 0.5 + 1e-12)
    assert np.all(np.abs(cmd[:, 1]) <= 3.0 + 1e-12)
    assert np.all(np.abs(cmd[:, 2]) <= 0.5 + 1e-12)
    speed = np.linalg.norm(out["x_dot"][:, :2], axis=1)
    assert np.all(speed <= 0.5 + 1e-12)
    assert np.all(np.isfinite(out["x_ddddot"]))


def test_transition_reaches_target_after_tau_then_exact_arc():
    tau = 0.3
    s = advance(MotionState.steady([0.5, 0.0, 0.0]), 0.0, tau, [0.5, 2.0, 0.0])
    later = advance(s, tau, tau)
    assert later.pending.shape == (0, 4)
    out = evaluate(later, None, np.array([0.0, 0.5]), tau)
    ref = forward_arcs(later.position, later.yaw, np.array([[0.5, 2.0, 0.0]]), np.array([0.0, 0.5]))
    for key in KEYS:
        assert np.allclose(out[key], ref[key], atol=1e-12)


def test_air_end_points_product_structure_matches_direct():
    lib = air_library(n=7)
    s = advance(MotionState.steady([0.2, 0.3, 0.1], [1, 2, 3], 0.5), 0.0, 0.3, [0.1, -1.0, 0.0])
    pos, yaw = lib.end_points(s)
    direct = lib.evaluate(s, None, np.array([lib.duration]), order=0)
    assert np.allclose(pos, direct["x"][:, 0], atol=1e-12)
    assert np.allclose(yaw, direct["yaw"][:, 0], atol=1e-12)


def test_library_validation():
    with pytest.raises(ValueError, match="T must be > 0"):
        LibraryConfig(duration=0.0)
    with pytest.raises(ValueError, match="transition_time"):
        LibraryConfig(transition_time=-1.0)
    with pytest.raises(ValueError, match="ground library"):
        ForwardArcLibrary(table4_space("v_z", "omega"), "ground")
    with pytest.raises(ValueError, match="kind"):
        ForwardArcLibrary(table4_space("omega"), "boat")
    lib = ground_library()
    with pytest.raises(ValueError, match=r"\[0, T\]"):
        lib.evaluate(MotionState.at_rest(), None, np.array([2.0]))
    with pytest.raises(ValueError, match="finite"):
        MotionState(0.0, [np.nan, 0, 0], 0.0)


def test_zero_velocity_and_zero_duration_no_nan():
    lib = ground_library(v_x=0.0)
    out = lib.evaluate(MotionState.at_rest(), None, np.array([0.0, 0.5, 1.0]))
    for v in out.values():
        assert np.all(np.isfinite(v))
    assert np.allclose(out["x"], 0.0)


def _air_state_after(switches):
    """A 5³ air library and the state after ``switches`` ((gap s, flat index), …)."""
    lib = ForwardArcLibrary(table4_space("v_x", "v_z", "omega", n=5), "air")
    s = MotionState.steady([0.1, 0.5, 0.0], [1, 2, 3], 0.2)
    for gap, idx in switches:
        s = advance(s, gap, lib.transition_time, lib.commands(idx)[0])
    return lib, s


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.0, 0.4), st.integers(0, 124)), min_size=0, max_size=4),
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20),
)
def test_kernel_matches_numpy_reference(switches, times):
    from mpteleop.primitives.kinematics import evaluate_reference

    lib, s = _air_state_after(switches)
    tau = lib.transition_time
    deltas = lib.commands(np.arange(0, 125, 7)) - s.command
    r = np.array(times)
    a = evaluate(s, deltas, r, tau)
    b = evaluate_reference(s, deltas, r, tau)
    for key in b:
        assert np.allclose(a[key], b[key], atol=1e-11, rtol=1e-11), key


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.0, 0.4), st.integers(0, 124)), min_size=0, max_size=4),
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=12),
    st.integers(0, 4),
)
def test_candidates_evaluated_together_equal_one_by_one(switches, times, order):
    """The kernel shares the candidate-independent terms; the result must not depend on
    which other candidates are evaluated with a candidate (to the bit)."""
    lib, s = _air_state_after(switches)
    tau = lib.transition_time
    deltas = lib.commands(np.arange(0, 125, 11)) - s.command
    r = np.array(times)
    together = evaluate(s, deltas, r, tau, order=order)
    for k in range(len(deltas)):
        alone = evaluate(s, deltas[k : k + 1], r, tau, order=order)
        for key, value in alone.items():
            np.testing.assert_array_equal(together[key][k : k + 1], value, err_msg=key)


@settings(max_examples=40, deadline=None)
@given(
    st.floats(0.0, 0.4),
    st.floats(0.0, 0.6),
    st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3),
    st.floats(-4.0, 4.0),
)
def test_relocate_replaces_only_the_pose(gap, later, position, yaw):
    """A relocated trajectory keeps its command, blends and index, starts at the new pose,
    moves from it exactly as the old one moved from its own pose, and is unchanged before."""
    tau = 0.3
    traj = Trajectory(MotionState.at_rest([0, 0, 0], 0.3), tau)
    traj.switch(0.1, np.array([0.4, 1.2, 0.0]), 7)
    before = traj.sample(np.array([0.0, 0.05, 0.09]), order=1)
    old = traj.state_at(0.1 + gap)
    new = traj.relocate(0.1 + gap, np.array(position), yaw)
    assert traj.segments[-1].index == 7 and new.t == pytest.approx(old.t)
    assert np.array_equal(new.command, old.command)
    assert np.array_equal(new.pending, old.pending)
    assert np.allclose(new.position, position) and new.yaw == yaw
    t = np.array([0.1 + gap + later])
    a = evaluate(old, None, t - old.t, tau, order=1)
    b = traj.sample(t, order=1)
    # same speed and turn rate; the displacement is the old one's turned by the yaw change
    speed_old, speed_new = np.linalg.norm(a["x_dot"][0, 0, :2]), np.linalg.norm(b["x_dot"][0, :2])
    assert speed_new == pytest.approx(speed_old, abs=1e-12)
    assert b["yaw"][0] - yaw == pytest.approx(a["yaw"][0, 0] - old.yaw, abs=1e-9)
    c, s = np.cos(yaw - old.yaw), np.sin(yaw - old.yaw)
    d = a["x"][0, 0, :2] - old.position[:2]
    assert np.allclose(b["x"][0, :2] - new.position[:2], [c * d[0] - s * d[1], s * d[0] + c * d[1]])
    after = traj.sample(np.array([0.0, 0.05, 0.09]), order=1)
    for key in before:
        assert np.array_equal(before[key], after[key])


def test_relocate_refuses_a_bad_pose_or_time():
    traj = Trajectory(MotionState.at_rest([0, 0, 0], 0.0), 0.3)
    traj.switch(1.0, np.array([0.4, 0.0, 0.0]), 3)
    n = len(traj.segments)
    with pytest.raises(ValueError, match="precedes"):
        traj.relocate(0.5, np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="finite"):
        traj.relocate(1.5, np.array([np.nan, 0, 0]), 0.0)
    with pytest.raises(ValueError, match="finite"):
        traj.relocate(1.5, np.zeros(3), np.inf)
    assert len(traj.segments) == n
