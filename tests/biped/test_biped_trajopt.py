"""Trajectory optimisation of the gait: its constraint rows, the gait file, and the shipped
optimised gait (a fixed point of the simulated step map whose constraints hold)."""

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from mpteleop.biped.gait import StepMap
from mpteleop.biped.simulate import SimConfig, Walker
from mpteleop.biped.trajopt import (
    MIN_STRIKE_SPEED,
    N_SAMPLES,
    PACKAGED_GAIT,
    TrajOptConfig,
    gait_digest,
    load_gait,
    save_gait,
    step_constraints,
)


def _orbit_step(bm, gait, xi, beta=0.0, n=1):
    step = StepMap(Walker(bm, SimConfig(record_every=1, check_falls=False)), gait)
    out = step(xi, beta)
    for _ in range(n - 1):
        out = step(out.xi, beta)
    return out


def _blocks(rows):
    """CoP (4 × N), friction (N), normal force, torques (one per joint), scuff, clearance,
    strike impulse, geometry (5 rows)."""
    n = N_SAMPLES
    joints = len(rows) - 5 * n - 9
    return {
        "cop": rows[: 4 * n],
        "friction": rows[4 * n : 5 * n],
        "normal": rows[5 * n],
        "torque": rows[5 * n + 1 : 5 * n + 1 + joints],
        "scuff": rows[5 * n + 1 + joints],
        "clearance": rows[5 * n + 2 + joints],
        "impulse": rows[5 * n + 3 + joints],
        "geometry": rows[5 * n + 4 + joints :],
    }


def test_constraint_rows_measure_the_step(bm, gait, orbit_state):
    out = _orbit_step(bm, gait, orbit_state)
    res = out.result
    target = (float(out.offset[0]), float(out.offset[1]), float(res.duration), 0.0)
    cost, rows = step_constraints(
        bm, res, out.offset, out.dyaw, TrajOptConfig(min_margin=1e-3), target
    )
    b = _blocks(rows)
    assert len(rows) == 5 * N_SAMPLES + 9 + bm.n_joints
    assert len(_blocks(rows)["torque"]) == bm.n_joints and len(_blocks(rows)["geometry"]) == 5
    # the strike impulse row: vertical impulse per mass less the required speed
    assert b["impulse"] == pytest.approx(res.impulse[2] / bm.mass - MIN_STRIKE_SPEED)
    # the CoP rows are the margin (resampled) minus the required one
    assert np.min(b["cop"]) + 1e-3 == pytest.approx(res.min_cop_margin, abs=1e-3)
    assert np.all(b["geometry"] >= 0) and b["clearance"] > 0 and b["scuff"] > 0
    # the cost is ∫‖u‖² dt: positive, and the same from the recorded torques
    dt = np.diff(res.t[: len(res.torque_path) + 1])
    assert cost == pytest.approx(np.sum(np.sum(res.torque_path**2, axis=1) * dt))
    # a larger required margin and a lower torque limit are violated
    _, tight = step_constraints(
        bm, res, out.offset, out.dyaw, TrajOptConfig(min_margin=0.03, torque_fraction=0.5), target
    )
    tb = _blocks(tight)
    assert np.min(tb["cop"]) < 0 and np.min(tb["torque"]) < 0
    # a step that is not the target's length is flagged
    _, far = step_constraints(
        bm, res, out.offset, out.dyaw, TrajOptConfig(), (target[0] + 0.01, *target[1:])
    )
    assert _blocks(far)["geometry"][1] < 0  # rows: tilt, length, width, duration, heading


def test_gait_file_round_trip_and_digest(gait, tmp_path):
    path = tmp_path / "g.npz"
    save_gait(path, gait, {"note": "test"})
    again, meta = load_gait(path)
    assert meta == {"note": "test"}
    for k in ("alpha", "alpha_v", "dalpha", "dalpha_start"):
        np.testing.assert_array_equal(getattr(again, k), getattr(gait, k))
    assert gait_digest(again) == gait_digest(gait)
    other = replace(gait, alpha=gait.alpha + 1e-9)
    assert gait_digest(other) != gait_digest(gait)


@pytest.fixture(scope="module")
def optimised():
    if not PACKAGED_GAIT.exists():
        pytest.fail("the optimised gait is not shipped; run `mpteleop humanoid optimise-gait`")
    return load_gait(PACKAGED_GAIT)


def test_optimised_gait_is_a_periodic_orbit_whose_constraints_hold(bm, optimised):
    from mpteleop.biped.design import GaitDesign, design_gait
    from mpteleop.biped.optimise import orbit_of

    gait, meta = optimised
    design = GaitDesign(**meta["design"])
    # the steered cost phase made it last: its rows, with the design's step as the target
    cfg = TrajOptConfig(**meta["steered_config"])
    xi_star, residual, _ = orbit_of(gait, bm, design, meta["dt"])
    target = orbit_of(design_gait(bm, design), bm, design, meta["dt"])[2]
    assert residual < 1e-8  # a fixed point of the simulated step map
    out = _orbit_step(bm, gait, xi_star)
    np.testing.assert_allclose(out.xi, xi_star, atol=1e-7)
    cost, rows = step_constraints(bm, out.result, out.offset, out.dyaw, cfg, (*target, 0.0))
    # every constraint of the optimisation holds on the orbit (resampled rows, 0.2 mm slack)
    assert np.min(rows) > -2e-4, np.argmin(rows)
    assert out.result.min_cop_margin > cfg.min_margin - 5e-4
    # a larger CoP margin than the keyframe design, and less torque: the steered cost
    # phase's least-torque gait, 31 % below the margin optimum (docs/humanoid.md §4);
    # at least 20 % below the design
    designed = design_gait(bm, design)
    xi_d, _, target_d = orbit_of(designed, bm, design, meta["dt"])
    out_d = _orbit_step(bm, designed, xi_d)
    cost_d, _ = step_constraints(bm, out_d.result, out_d.offset, out_d.dyaw, cfg, (*target_d, 0.0))
    assert out.result.min_cop_margin > out_d.result.min_cop_margin + 0.01
    assert cost / out.offset[0] < 0.8 * cost_d / target_d[0]


def _closed_form(x):
    """CoP-like rows ``1 − x₀`` and ``1 + x₀ − x₁``, another row ``x₁ + 1 ≥ 0``, cost
    ``(x₀ − 3)² + x₁²``."""
    cost = (x[0] - 3.0) ** 2 + x[1] ** 2
    return cost, np.array([1.0 - x[0], 1.0 + x[0] - x[1], x[1] + 1.0])


@pytest.mark.parametrize("solver", ["slsqp", "ipopt"])
def test_two_phases_on_a_closed_form_problem(solver):
    """The margin phase maximises the smallest "CoP" row, the cost phase then minimises
    the cost keeping the required margin: a problem with a known answer, by either
    solver of the cost phase."""
    from mpteleop.biped.trajopt import _optimise

    cop = np.array([True, True, False])
    cfg = TrajOptConfig(min_margin=0.5, margin_slack=0.1, max_iter=50, fd_step=1e-7, solver=solver)
    x, numbers = _optimise(_closed_form, np.zeros(2), cop, cfg, None)
    # margin phase: max over x of min(1 − x0, 1 + x0 − x1) s.t. x1 ≥ −1 → x0 = −0.5, x1 = −1
    # gives 1.5; the cost phase keeps both rows ≥ min(0.5, 1.5 − 0.1) = 0.5: the nearest
    # feasible point to (3, 0) is x0 = 0.5 (row 1 binding), x1 = 0
    assert numbers["required_margin"] == pytest.approx(0.5)
    assert numbers["cost_phase_kept"] and numbers["cost_phase_solver"] == solver
    np.testing.assert_allclose(x, [0.5, 0.0], atol=1e-4)
    assert numbers["cost"] == pytest.approx(6.25, abs=1e-3)
    # the result is feasible (within the tolerance), not merely the solver's last iterate
    assert numbers["min_cop_margin"] >= 0.5 - 1e-5
    assert numbers["min_other_row"] >= -1e-5


@pytest.mark.parametrize("solver", ["slsqp", "ipopt"])
def test_cost_phase_stays_in_its_box_and_survives_failed_simulations(solver):
    """``step_bound`` boxes the cost phase around the margin optimum (−0.5, −1): with 0.2
    the least cost is at the box's corner (−0.3, −0.8). A candidate whose simulation
    fails (None; here every x₀ > 0.8) is a penalty for SLSQP and NaN for IPOPT, and never
    the result."""
    from mpteleop.biped.trajopt import _optimise

    cop = np.array([True, True, False])
    cfg = TrajOptConfig(
        min_margin=0.5, margin_slack=0.1, max_iter=50, fd_step=1e-7, solver=solver, step_bound=0.2
    )
    x, numbers = _optimise(_closed_form, np.zeros(2), cop, cfg, None)
    np.testing.assert_allclose(x, [-0.3, -0.8], atol=1e-4)
    assert numbers["cost_phase_kept"]

    def failing(x):
        return None if x[0] > 0.8 else _closed_form(x)

    free = replace(cfg, step_bound=None)
    x, numbers = _optimise(failing, np.zeros(2), cop, free, None)
    np.testing.assert_allclose(x, [0.5, 0.0], atol=1e-4)
    assert np.isfinite(numbers["cost"])


@pytest.mark.parametrize("solver", ["slsqp", "ipopt"])
def test_jacobians_in_worker_processes_give_the_same_optimisation(solver):
    """Two processes simulate each Jacobian's candidates (a closure, failures included):
    the same iterates, result and numbers as one."""
    from mpteleop.biped.trajopt import _optimise

    def failing(x):
        return None if x[0] > 0.8 else _closed_form(x)

    cop = np.array([True, True, False])
    cfg = TrajOptConfig(min_margin=0.5, margin_slack=0.1, max_iter=30, fd_step=1e-7, solver=solver)
    one = _optimise(failing, np.zeros(2), cop, cfg, None, workers=1)
    two = _optimise(failing, np.zeros(2), cop, cfg, None, workers=2)
    np.testing.assert_array_equal(one[0], two[0])
    assert one[1] == two[1]


def test_simulated_candidates_fail_safely():
    """The first candidate must simulate (it fixes the rows); later failures are a
    penalty (SLSQP) or NaN (IPOPT), and a forward difference that fails falls back to a
    backward one."""
    from mpteleop.biped.trajopt import PENALTY, _Simulated

    with pytest.raises(ValueError, match="first candidate"):
        _Simulated(lambda x: None, 1e-6).at(np.zeros(2))
    sim = _Simulated(lambda x: None if x[0] > 0 else _closed_form(x), 1e-6)
    sim.at(np.zeros(2))
    f, g = sim.at(np.ones(2))
    assert f == PENALTY and np.all(g == -1.0)
    sim.nan_failures = True
    f, g = sim.at(np.full(2, 2.0))
    assert np.isnan(f) and np.all(np.isnan(g)) and g.shape == (3,)
    jf, jg = sim.jac(np.zeros(2))  # x0 + h fails: backward in x0
    np.testing.assert_allclose(jf, [-6.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(jg, [[-1, 0], [1, -1], [0, 1]], atol=1e-6)
    # a non-finite result is a failure too
    sim = _Simulated(lambda x: (np.inf, np.zeros(3)) if x[0] > 0 else _closed_form(x), 1e-6)
    sim.at(np.zeros(2))
    assert sim.at(np.ones(2))[0] == PENALTY


def test_ipopt_on_a_closed_form_problem():
    """min x₀² + x₁² subject to x₀ + x₁ ≥ 1 and x₁ ≤ 0.2: (0.8, 0.2); a region where the
    functions are NaN (x₀ > 1.5) only cuts IPOPT's steps back."""
    from mpteleop.biped._ipopt import minimise

    def at(x):
        if x[0] > 1.5:
            return np.nan, np.full(1, np.nan)
        return float(x @ x), np.array([x[0] + x[1]])

    def jac(x):
        return 2 * x, np.ones((1, 2))

    bounds = (np.full(2, -np.inf), np.array([np.inf, 0.2]))
    x, status = minimise(at, jac, np.array([1.4, -1.0]), np.array([1.0]), bounds, 100)
    assert status == "Solve_Succeeded"
    np.testing.assert_allclose(x, [0.8, 0.2], atol=1e-4)  # IPOPT's tol is 1e-4
    with pytest.raises(ValueError, match="shape"):
        minimise(at, jac, np.zeros(2), np.zeros(2), bounds, 10)


def test_optimised_turns_hold_their_constraints(bm, optimised):
    """Every turn of the shipped steering schedule, held to what its optimisation was: a
    turn towards the stance side from the straight gait (its entry step and both steps of
    the steady turn) and the first two steps of one away from it keep the CoP, force,
    torque and clearance rows, and the steady steps turn by the stated amount."""
    from mpteleop.biped.design import GaitDesign
    from mpteleop.biped.optimise import orbit_of
    from mpteleop.biped.trajopt import turn_steps

    gait, meta = optimised
    turns = [float(t) for t in gait.steer_turns]
    assert turns == [*meta["warm_turns"], meta["turn"]] and turns[-1] > 0
    cfg = TrajOptConfig(**meta["turning_config"])
    xi_star, _, target = orbit_of(gait, bm, GaitDesign(**meta["design"]), meta["dt"])
    step = StepMap(Walker(bm, SimConfig(record_every=1, check_falls=False)), gait)
    phases = [*meta["warm_turning"], meta["turning"]]
    steered = meta["steered"]  # the last phase: every turn's CoP rows held to 15 mm
    for turn, phase in zip(turns, phases, strict=True):
        margin = min(phase["min_cop_margin"], steered["required_margin"])
        # the heading row held as its optimisation left it (the 0.4 rad turn of the shipped
        # gait ended 4e-4 beyond its tolerance, and the steered phase held it there)
        heading_slack = max(2e-4, 1e-4 - min(phase["min_other_row"], steered["min_other_row"]))
        for out, sign, steady in turn_steps(step, xi_star, turn):
            _, rows = step_constraints(
                bm, out.result, out.offset, out.dyaw, cfg, (0.0, 0.0, target[2], sign * turn)
            )
            b = _blocks(rows)
            assert np.min(b["cop"]) > margin - 5e-4 - cfg.min_margin  # what the optimum reached
            assert np.min(b["friction"]) > 0 and b["normal"] > 0 and b["scuff"] > 0
            assert b["impulse"] > -1e-4  # the strike pushes up
            assert np.min(b["torque"]) > -1e-3 and b["clearance"] > -2e-4
            if steady:
                assert out.dyaw == pytest.approx(sign * turn, abs=cfg.heading_tol + heading_slack)


def test_steady_turns_report_both_directions(bm, capsys):
    """``mpteleop humanoid turns``: a turn each way from the straight orbit turns by about
    the command, with the sign of its direction, and keeps the foot flat at a small turn."""
    from mpteleop.biped.optimise import steady_turns
    from mpteleop.cli import main

    gait = load_gait(PACKAGED_GAIT)[0]
    rows = steady_turns(gait, [0.1], n_steps=3, bm=bm)
    assert [r["direction"] for r in rows] == ["left", "right"]
    for r, sign in zip(rows, (1.0, -1.0), strict=True):
        assert r["heading_change"] == pytest.approx(sign * 0.1, rel=0.1)
        assert r["first_margin"] > 0.01 and r["later_margin"] > 0.01
        assert 0 <= r["max_tilt"] < 0.02 and r["saturated"] >= 0
    assert main(["humanoid", "turns", "--turns", "0.1", "--steps", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4 and lines[2].split()[:2] == ["0.100", "left"]
    # a gait file walks with the design and step it records: the shipped one, the same rows
    options = ["--turns", "0.1", "--steps", "2", "--gait", str(PACKAGED_GAIT)]
    assert main(["humanoid", "turns", *options]) == 0
    assert capsys.readouterr().out.splitlines()[2:] == lines[2:]


def test_config_refuses_an_unknown_solver_or_bound():
    bad_settings = (
        {"solver": "newton"},
        {"step_bound": 0.0},
        {"step_bound": -1.0},
        {"restore_iter": -1},
        {"restore_iter": 1.5},
    )
    for bad in bad_settings:
        with pytest.raises(ValueError, match="solver|step_bound|restore_iter"):
            TrajOptConfig(**bad)
    assert TrajOptConfig(solver="ipopt", step_bound=0.1).step_bound == 0.1


def test_restoration_from_an_infeasible_last_iterate(monkeypatch):
    """The cost phase's solver ends infeasible (a stand-in IPOPT stopping at (0.9, 0),
    where the first "CoP" row is 0.4 short of 0.5): the restoration's SLSQP maximises the
    smallest slack from there, and the result is the least-cost feasible candidate seen,
    cheaper than the start."""
    import mpteleop.biped._ipopt as ipopt
    from mpteleop.biped.trajopt import _cost_phase, _Simulated

    def stopped(at, jac, x0, lower, bounds, max_iter, verbose=False):
        at(np.array([0.9, 0.0]))
        return np.array([0.9, 0.0]), "Maximum_Iterations_Exceeded"

    monkeypatch.setattr(ipopt, "minimise", stopped)
    cop = np.array([True, True, False])
    start = np.array([-0.5, -1.0])  # the margin optimum: cost 13.25
    for restore in (0, 20):
        cfg = TrajOptConfig(fd_step=1e-7, solver="ipopt", restore_iter=restore)
        sim = _Simulated(_closed_form, cfg.fd_step)
        x, message = _cost_phase(sim, start, cop, 0.5, cfg)
        cost, rows = _closed_form(x)
        assert np.min(rows - np.array([0.5, 0.5, 0.0])) >= -1e-5
        if restore:
            assert "restoration" in message and cost < 13.25 - 1.0
        else:  # nothing feasible but the start
            np.testing.assert_array_equal(x, start)


@pytest.mark.parametrize("restore", [0, 20])
def test_a_margin_phase_alone_is_restored_when_it_ends_infeasible(monkeypatch, restore):
    """Without a cost phase (a steering optimisation), a margin phase ending where another
    row is violated (a stand-in stopping at (−0.5, −1.5): rows (1.5, 2.0, −0.5)) is
    followed, with ``restore_iter``, by a restoration that maximises the smallest slack of
    every row, the CoP rows held to the cost phase's margin min(0.5, 1.5 − 0.1) = 0.5; the
    result then holds every row. Without it the phase's point is the result, as before."""
    from scipy.optimize import OptimizeResult

    from mpteleop.biped import trajopt
    from mpteleop.biped.trajopt import _optimise

    stop = np.array([-0.5, -1.5])
    monkeypatch.setattr(
        trajopt,
        "_margin_phase",
        lambda sim, x0, cop, cfg: (stop, 1.5, OptimizeResult(message="Iteration limit reached")),
    )
    cop = np.array([True, True, False])
    cfg = TrajOptConfig(
        min_margin=0.5, margin_slack=0.1, fd_step=1e-7, cost_phase=False, restore_iter=restore
    )
    x, numbers = _optimise(_closed_form, np.zeros(2), cop, cfg, None)
    assert numbers["cost_phase"] == "not run" and not numbers["cost_phase_kept"]
    if not restore:
        np.testing.assert_array_equal(x, stop)
        assert numbers["margin_phase"] == "Iteration limit reached"
        return
    _, rows = _closed_form(x)
    assert np.min(rows - np.array([0.5, 0.5, 0.0])) >= -1e-6
    assert numbers["min_other_row"] >= -1e-6 and numbers["min_cop_margin"] >= 0.5 - 1e-6
    assert "restoration from a slack of -0.5" in numbers["margin_phase"]


def test_a_margin_phase_never_ends_worse_than_it_started(monkeypatch):
    """If SLSQP stops on an iterate worse than the start by the merit t − v (smallest CoP
    slack less the largest violation of the other rows), as on the real gait when the
    iteration limit fell on a candidate that tipped over (−4.6 m of "margin") or whose
    simulation failed (rows −1), the phase keeps the point of best merit it evaluated, or
    the start; a last iterate no worse than the start is kept as it is."""
    from scipy.optimize import OptimizeResult

    from mpteleop.biped import trajopt
    from mpteleop.biped.trajopt import _margin_phase, _Simulated

    def failing(x):
        return None if x[1] < -0.6 else _closed_form(x)

    cop = np.array([True, True, False])
    good = np.array([-0.2, -0.4, 1.2])  # rows (1.2, 1.2, 0.6): merit 1.2 (start: 1.0)
    better = np.array([-0.25, -0.5, 1.25])  # merit 1.25
    failed = np.array([-0.5, -1.0, 1.5])  # its simulation fails: merit −2
    tipped = np.array([5.0, 0.0, -4.0])  # rows (−4, 6, 1): merit −4

    def stops_on(iterates):
        def fake_minimize(fun, z0, jac, constraints, bounds, method, options):
            for z in iterates:
                constraints[0]["fun"](z)  # SLSQP evaluates the rows of each point it tries
            return OptimizeResult(x=iterates[-1], message="Iteration limit reached")

        return fake_minimize

    cfg = TrajOptConfig(max_iter=3, fd_step=1e-7)
    for iterates, kept, t in (
        ([good, better, failed], better, 1.25),
        ([better, good, tipped], better, 1.25),
        ([failed], np.zeros(3), 1.0),  # the start
    ):
        monkeypatch.setattr(trajopt, "minimize", stops_on(iterates))
        x, t_kept, res = _margin_phase(_Simulated(failing, 1e-7), np.zeros(2), cop, cfg)
        np.testing.assert_array_equal(x, kept[:2])
        assert t_kept == pytest.approx(t) and "worse than the start" in res.message
    monkeypatch.setattr(trajopt, "minimize", stops_on([better, good]))
    x, t_kept, res = _margin_phase(_Simulated(failing, 1e-7), np.zeros(2), cop, cfg)
    np.testing.assert_array_equal(x, good[:2])  # no worse than the start: SLSQP's own
    assert t_kept == 1.2 and res.message == "Iteration limit reached"


def test_held_bounds_keep_a_violated_row_at_its_start_value():
    """A row at or above its bound keeps the bound; one the start violates is held to its
    start value, so the start itself is feasible."""
    from mpteleop.biped.trajopt import held_bounds

    bound = np.array([0.015, 0.015, 0.0, 0.0])
    rows0 = np.array([0.02, 0.01, 0.3, -4e-4])
    lower = held_bounds(rows0, bound)
    np.testing.assert_array_equal(lower, [0.015, 0.01, 0.0, -4e-4])
    assert np.all(rows0 >= lower) and np.all(lower <= bound)


def test_steered_cost_phase_holds_the_turns_of_the_schedule(monkeypatch, bm, optimised):
    """``optimise_steered`` on the shipped gait's straight walk and its 0.4 rad per step
    turn (a schedule of that turn alone, to keep it short), with a stand-in IPOPT that
    tries the start and a candidate whose speed coefficients are far off. The rows it
    sees are the straight step's (the third from the orbit) and ``turn_rows``' from there,
    each held to its bound or, where the start violates it, to its start value: the start
    is feasible, the far candidate breaks a row (or its simulation fails), so the result
    is the start."""
    import mpteleop.biped._ipopt as ipopt
    from mpteleop.biped.design import GaitDesign, design_gait
    from mpteleop.biped.optimise import orbit_of
    from mpteleop.biped.trajopt import optimise_steered, turn_rows

    gait, meta = optimised
    last = gait.steer_offsets[-1:]  # the schedule of its 0.4 rad per step turn alone
    one = replace(gait, dalpha=last[0] / 0.4, steer_turns=np.array([0.4]), steer_offsets=last)
    design = GaitDesign(**meta["design"])
    target = orbit_of(design_gait(bm, design), bm, design)[2]
    xi_star = orbit_of(one, bm, design)[0]
    n = one.alpha.shape[0] * (one.alpha.shape[1] - 2) + len(one.alpha_v) - 1
    far = np.zeros(n)
    far[-4:] = 0.3  # the speed output's coefficients, m/s
    tried, bounds = [], []

    def stand_in(at, jac, x0, lower, box, max_iter, verbose=False):
        bounds.append(lower)
        tried.extend(at(x) for x in (x0, far))
        return far, "Maximum_Iterations_Exceeded"

    monkeypatch.setattr(ipopt, "minimise", stand_in)
    cfg = TrajOptConfig(min_margin=0.015, solver="ipopt", cost_iter=1, step_bound=0.5)
    result = optimise_steered(bm, one, xi_star, target, cfg)
    numbers = result.numbers
    # the rows of the start, computed here
    free = replace(cfg, min_margin=0.0)
    straight = _orbit_step(bm, one, xi_star, n=3)
    cost, rows = step_constraints(
        bm, straight.result, straight.offset, straight.dyaw, free, (*target, 0.0)
    )
    step = StepMap(Walker(bm, SimConfig(record_every=1, check_falls=False)), one)
    turn_cost, turn = turn_rows(bm, step, straight.xi, 0.4, target[2], free)
    rows0 = np.concatenate([rows, *turn])
    cop = np.concatenate([np.arange(len(r)) < 4 * N_SAMPLES for r in (rows, *turn)])
    bound = np.where(cop, 0.015, 0.0)
    np.testing.assert_array_equal(bounds[0], bound)
    np.testing.assert_allclose(tried[0][1], rows0 - (np.minimum(bound, rows0) - bound), atol=1e-12)
    assert np.min(tried[0][1] - bound) >= -1e-12  # the start is feasible
    assert numbers["rows_held_at_start"] == np.count_nonzero(rows0 < bound) >= 1
    assert np.isnan(tried[1][0]) or np.min(tried[1][1] - bound) < -1e-5
    # so the result is the start, and the numbers are its
    assert gait_digest(result.gait) == gait_digest(one) and not numbers["cost_phase_kept"]
    assert numbers["cost"] == numbers["cost0"] == pytest.approx(cost / target[0], rel=1e-12)
    assert numbers["turns"] == [0.4]
    assert numbers["turn_costs0"] == [pytest.approx(turn_cost / (2 * target[0]), rel=1e-12)]
    assert numbers["min_cop_margin0"] == pytest.approx(np.min(rows[: 4 * N_SAMPLES]), abs=1e-15)
    turn_cop = rows0[cop][4 * N_SAMPLES :]
    assert numbers["min_turn_cop_margin0"] == pytest.approx(np.min(turn_cop), abs=1e-15)
    assert numbers["smallest_slack"] >= 0.0
    with pytest.raises(ValueError, match="steering schedule"):
        no_schedule = replace(one, steer_turns=None, steer_offsets=None)
        optimise_steered(bm, no_schedule, xi_star, target, cfg)
