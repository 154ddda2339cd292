"""Gait library (a small one shipped for the tests), cache keys, the DLQR closed loop and
the biped vehicle, against the full hybrid simulation."""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from mpteleop.biped.gait_library import PACKAGED, GaitLibrary
from mpteleop.biped.library import (
    LibrarySpec,
    load_tables,
    save_tables,
    spec_of_file,
    stored_key,
)

SMALL = Path(__file__).parent / "data" / "small_library.npz"


@pytest.fixture(scope="module")
def lib(bm):
    spec = spec_of_file(SMALL)
    return GaitLibrary(spec, load_tables(SMALL, spec))


def test_small_library_matches_the_code_version(bm):
    """The test library (and so its numbers) was built by the current code and spec; if
    this fails, rebuild it: ``mpteleop humanoid build-library --n-psi 3 --n-table 5
    --out tests/biped/data/small_library.npz``."""
    spec = spec_of_file(SMALL)
    assert stored_key(SMALL) == spec.key()


def test_packaged_library_matches_the_code_version(bm):
    """The shipped 101-heading library is the default spec's, built by this code."""
    assert PACKAGED.exists()
    assert stored_key(PACKAGED) == LibrarySpec().key()
    spec = spec_of_file(PACKAGED)
    assert spec == LibrarySpec()


def test_cache_rejects_other_specs_and_round_trips(lib, tmp_path):
    path = tmp_path / "lib.npz"
    save_tables(path, lib.spec, lib.tables)
    again = load_tables(path, lib.spec)
    np.testing.assert_array_equal(again["K"], lib.tables["K"])
    other = LibrarySpec(n_psi=lib.spec.n_psi, psi_max=0.3, n_table=lib.spec.n_table)
    with pytest.raises(ValueError, match="key"):
        load_tables(path, other)
    with pytest.raises(FileNotFoundError, match="build-library"):
        GaitLibrary.load(other, cache_dir=tmp_path)


def test_library_numbers(lib):
    s = lib.summary()
    assert np.all(s["residual"] < 1e-8)  # fixed points of the simulated two-step map
    assert np.all(s["spectral_radius"] < 1.0)  # closed-loop eigenvalues in the unit circle
    assert np.all(s["min_cop_margin"] > 0)  # feet stay flat
    i0 = int(np.argmin(np.abs(lib.psi)))
    assert abs(s["heading_change"][i0]) < 1e-6
    turning = np.abs(lib.psi) > 1e-9
    assert np.all(np.sign(s["heading_change"][turning]) == np.sign(lib.psi[turning]))
    # mirror symmetry of ±ψ
    np.testing.assert_allclose(s["heading_change"], -s["heading_change"][::-1], atol=1e-12)
    # DLQR heading loop: |eig(A − BK)| < 1 and the heading gain as designed
    t = lib.tables
    eig = np.linalg.eigvals(t["A"] - t["B"] @ t["K"])
    assert np.max(np.abs(eig)) < 1.0
    # deadbeat: heading gain ≈ 1 / (landing-yaw gain), heading eigenvalue ≈ 0
    assert 0.9 < t["K"][0, 0] < 1.0
    assert np.max(np.abs(eig)) < 0.15
    # the space and the unicycle commands the loop sees
    assert lib.space.names == ("psi",) and lib.size == lib.spec.n_psi
    cmd = lib.commands()
    np.testing.assert_allclose(cmd[:, 1] * s["duration"], s["heading_change"])


def test_walking_speed_matches_the_scenarios(lib):
    from mpteleop.scenarios.scenario import WALKING_SPEED

    s = lib.summary()
    i0 = int(np.argmin(np.abs(lib.psi)))
    assert s["step_length"][i0] / s["duration"][i0] == pytest.approx(WALKING_SPEED, rel=0.05)


def test_dlqr_closed_loop_converges_in_the_full_simulation(bm, lib):
    """An absolute heading target 0.04 rad away: the full simulation nearly reaches it in
    one step (the DLQR heading loop is close to deadbeat) and stays there."""
    from mpteleop.biped.gait import HeadingController, StepMap
    from mpteleop.biped.library import spec_gait
    from mpteleop.biped.simulate import Walker

    t = lib.tables
    hc = HeadingController(t["xi_star"], t["A"], t["B"], t["K"], lib.spec.beta_max)
    step = StepMap(Walker(bm), spec_gait(lib.spec, bm))
    xi, heading, target = t["xi_star"].copy(), 0.0, 0.04
    errors = []
    for k in range(6):
        sigma = 1.0 if k % 2 == 0 else -1.0
        out = step(xi, hc.beta_m(sigma * (heading - target), xi))
        heading += sigma * out.dyaw
        xi = out.xi
        errors.append(heading - target)
    errors = np.abs(errors)
    rho = np.max(np.abs(np.linalg.eigvals(t["A"] - t["B"] @ t["K"])))
    assert rho < 0.15
    # one step removes the error but for the linear loop's rate and the linear model's
    # error (with the shipped gait 5.6 mrad of the 40 mrad are left after the first
    # step, rho = 0.068: a model error of 7 %, allowed 8 %); what is left later
    # (2.5 mrad with the shipped gait) is the straight gait's own yaw per step on the
    # real, not quite symmetric legs, which the loop holds
    assert errors[0] < 0.04 * (rho + 0.08)
    assert np.all(errors[1:] < 3e-3)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_heading_command_turns_by_the_library_amount_in_the_full_simulation(bm, lib, sign):
    """A primitive ψ changes the walking direction by the library's heading change, which
    is ψ up to the steering's nonlinearity: the full hybrid simulation, from the straight
    gait, the stance sole's yaw after each step of command ψ (the largest turn, both
    directions)."""
    from mpteleop.vehicles.biped import BipedVehicle

    i = lib.size - 1 if sign > 0 else 0
    psi = float(lib.psi[i])
    stated = float(lib.tables["heading_change"][i])
    assert abs(psi) == pytest.approx(lib.spec.psi_max)
    assert stated == pytest.approx(psi, rel=0.1)  # the library's amount: ≥ 0.9 ψ
    veh = BipedVehicle(lib, "full")
    veh.reset(np.zeros(3), 0.0)
    for _ in range(6):
        veh._take_step(psi)
    yaws = np.array([veh.steps[0]["sole"][2]] + [s["next_sole"][2] for s in veh.steps])
    # every step, the first too, within 3 % of the stated amount (left and right steps
    # differ by a few mrad: the G1's legs are not quite mirror images)
    np.testing.assert_allclose(np.diff(yaws), stated, atol=0.03 * abs(stated))
    assert np.diff(yaws)[-2:].mean() == pytest.approx(stated, rel=0.01)
    assert veh.diagnostics()["min_cop_margin_m"] > 0  # the feet stayed flat


def test_fast_path_matches_the_full_simulation(bm, lib):
    """Step map versus full simulation over 16 steps of a circle with the 3-heading test
    library and its 5 × 5 table (5.0 mm on the shipped gait; the whole-lap numbers of the
    default library are in docs/humanoid.md, from ``mpteleop humanoid verify-fast-path``)."""
    from mpteleop.humanoid.verify import compare_models

    rep = compare_models(lib, n_steps=16, radius=5.0)
    assert rep["fell_at_step"] == -1
    assert rep["max_position_difference_m"] < 0.006
    assert rep["max_heading_difference_rad"] < 0.005
    assert rep["max_duration_difference_s"] < 0.002


def test_mirrored_primitives_match_a_direct_simulation(bm, lib):
    """ψ < 0 entries are mirror images of ψ > 0 ones: check the left-stance primitive of
    the most negative heading against a direct full simulation of that step."""
    from mpteleop.biped.gait import HeadingController, StepMap
    from mpteleop.biped.library import N_PATH, relative_policy, spec_gait
    from mpteleop.biped.simulate import Walker

    t = lib.tables
    i = 0
    assert lib.psi[i] < 0
    hc = HeadingController(t["xi_star"], t["A"], t["B"], t["K"], lib.spec.beta_max)
    step = StepMap(Walker(bm), spec_gait(lib.spec, bm))
    policy = relative_policy(hc, float(lib.psi[i]))
    out = step(t["xi_star"], policy(0, t["xi_star"]))
    np.testing.assert_allclose(out.offset, t["step_foot"][i, 0, :2], atol=1e-5)
    assert out.dyaw == pytest.approx(t["step_foot"][i, 0, 2], abs=1e-5)
    com = out.result.com
    u = np.linspace(0.0, len(com) - 1.0, N_PATH)
    direct = np.stack([np.interp(u, np.arange(len(com)), com[:, k]) for k in range(3)], axis=1)
    np.testing.assert_allclose(direct, t["step_com"][i, 0], atol=1e-4)


def test_a_step_that_leaves_the_models_domain_is_a_table_cell_without_outcome():
    """A step of the table that raises a simulation error (a singular constrained system,
    as the 15-joint gait met at a large (γ, β)) is a cell without an outcome, like a fall
    for another reason: margin −1 and its β-neighbour's outcome, not a failed build."""
    from types import SimpleNamespace

    from mpteleop.biped.fastpath import N_BASE, build_step_table

    class FakeStep:
        bm = None

        def __call__(self, xi, beta):
            if beta > 0.3 and xi is not xi_star:  # a table step, not a row's start
                raise np.linalg.LinAlgError("Singular matrix")
            t = np.linspace(0.0, 0.5, 11)
            base = np.zeros((11, 7))
            base[:, 0], base[:, 6] = t, 1.0
            result = SimpleNamespace(duration=0.5, t=t, base=base, min_cop_margin=0.02 - beta / 100)
            return SimpleNamespace(
                offset=np.array([0.15, beta]), dyaw=beta, xi=xi + beta, result=result
            )

    xi_star = np.zeros(4)
    table = build_step_table(FakeStep(), xi_star, 0.4, n_grid=5)
    margin = table["table_margin"]
    assert margin.shape == (5, 5) and np.all(margin[:, -1] == -1.0)
    expected = 0.02 - np.linspace(-0.4, 0.2, 4) / 100  # the β grid's first four
    np.testing.assert_allclose(margin[:, :-1], np.broadcast_to(expected, (5, 4)))
    np.testing.assert_array_equal(table["table_dyaw"][:, -1], table["table_dyaw"][:, -2])
    assert table["table_base"].shape == (5, 5, N_BASE, 4)
    assert all(np.all(np.isfinite(v)) for v in table.values())


def test_the_step_table_is_exact_at_its_grid_points():
    """The cubic spline of the shipped 21 × 21 table passes through its full-simulation
    outcomes: SciPy's default iterative solver left ≈ 1e-6 rad there, which a walk summed
    step by step (0.36 mrad of heading over a lap of 840 steps)."""
    from mpteleop.biped.fastpath import StepTable

    t = GaitLibrary.load(LibrarySpec()).tables
    table = StepTable(t)
    grid = t["table_grid"]
    assert len(grid) == 21
    for i in range(0, 21, 4):
        for j in range(0, 21, 5):
            out = table(float(grid[i]), float(grid[j]))
            assert out["dyaw"] == pytest.approx(t["table_dyaw"][i, j], abs=1e-12)
            np.testing.assert_allclose(out["offset"], t["table_offset"][i, j], atol=1e-12)
            np.testing.assert_allclose(out["xi"], t["table_xi"][i, j], atol=1e-10)
            assert out["margin"] == pytest.approx(t["table_margin"][i, j], abs=1e-12)
