import pytest

pytest.importorskip("pinocchio")


@pytest.fixture(scope="session")
def bm():
    from mpteleop.biped.model import load_g1

    try:
        return load_g1()
    except FileNotFoundError:
        pytest.skip("example-robot-data (the humanoid extra) is not installed")


@pytest.fixture(scope="session")
def gait(bm):
    from mpteleop.biped.design import design_gait

    return design_gait(bm)


@pytest.fixture(scope="session")
def orbit_state(bm, gait):
    """A post-impact state on the straight periodic orbit (3 steps from the keyframes)."""
    from mpteleop.biped.design import initial_state
    from mpteleop.biped.gait import StepMap, reduced_state
    from mpteleop.biped.simulate import SimConfig, Walker

    q, v = initial_state(bm)
    warm = StepMap(Walker(bm, SimConfig(check_falls=False)), gait)
    xi = reduced_state(bm, q, v, "left")
    for _ in range(3):
        xi = warm(xi).xi
    return xi
