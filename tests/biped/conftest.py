"""The walker's fixtures: the model, its designed gait and a state on its orbit.

A test module that sets ``BOTH_MODELS = True`` runs its tests that use them on both model
sizes (12 joints, and 15 with the waist); otherwise on the default model (15 joints, the
shipped gait's and library's). The gait and the orbit state are computed once per model
size.
"""

from functools import cache

import pytest

from mpteleop.biped.sizes import DEFAULT_JOINTS, JOINT_COUNTS  # needs no pinocchio

pytest.importorskip("pinocchio")


def pytest_generate_tests(metafunc):
    if getattr(metafunc.module, "BOTH_MODELS", False) and "joints" in metafunc.fixturenames:
        metafunc.parametrize(
            "joints", JOINT_COUNTS, indirect=True, scope="module", ids=lambda n: f"{n}-joints"
        )


@cache
def _gait(joints: int):
    from mpteleop.biped.design import design_gait
    from mpteleop.biped.model import load_g1

    return design_gait(load_g1(joints))


@cache
def _orbit_state(joints: int):
    """A post-impact state on the straight periodic orbit (3 steps from the keyframes)."""
    from mpteleop.biped.gait import settled_state
    from mpteleop.biped.model import load_g1

    xi = settled_state(load_g1(joints), _gait(joints))
    xi.flags.writeable = False  # shared by the tests: they copy it to change it
    return xi


@pytest.fixture(scope="module")
def joints(request) -> int:
    """The model's actuated joints (the default unless the module runs ``BOTH_MODELS``)."""
    return getattr(request, "param", DEFAULT_JOINTS)


@pytest.fixture(scope="module")
def bm(joints):
    from mpteleop.biped.model import load_g1

    try:
        return load_g1(joints)
    except FileNotFoundError:
        pytest.skip("example-robot-data (the humanoid extra) is not installed")


@pytest.fixture(scope="module")
def gait(bm):
    return _gait(bm.n_joints)


@pytest.fixture(scope="module")
def orbit_state(bm, gait):
    return _orbit_state(bm.n_joints)
