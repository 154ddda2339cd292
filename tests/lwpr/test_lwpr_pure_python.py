"""The compiled kernels agree with the same kernels interpreted by Python (numba disabled)."""

import os
import subprocess
import sys
import textwrap

import numpy as np

from mpteleop.lwpr import LWPR, PAPER_TABLE3

SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    from mpteleop.lwpr import LWPR
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, size=(150, 2))
    Y = np.column_stack([np.sin(3 * X[:, 0]) * X[:, 1], X[:, 0] ** 2])
    m = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, meta=True, w_prune=0.7)
    m.partial_fit(X, Y)
    m.save(sys.argv[1])
""")


def test_numba_disabled_run_matches_compiled(tmp_path):
    path = tmp_path / "pure.npz"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", SCRIPT, str(path)], env=env, check=True, timeout=120)
    pure = LWPR.load(path)
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, size=(150, 2))
    Y = np.column_stack([np.sin(3 * X[:, 0]) * X[:, 1], X[:, 0] ** 2])
    fast = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, meta=True, w_prune=0.7)
    fast.partial_fit(X, Y)
    assert fast.n_rfs_per_output == pure.n_rfs_per_output
    for o in range(2):
        a, b = fast.rf_info(o), pure.rf_info(o)
        for key in a:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-12, err_msg=key)
    T = rng.uniform(-1, 1, size=(40, 2))
    np.testing.assert_allclose(fast.predict(T), pure.predict(T), rtol=1e-9, atol=1e-12)


def test_paper_table3_parameters_are_valid():
    m = LWPR(**PAPER_TABLE3).partial_fit(np.zeros((2, 4)), np.zeros(2))
    assert m.get_params()["penalty"] == 1.0 and m.n_rfs == 1
