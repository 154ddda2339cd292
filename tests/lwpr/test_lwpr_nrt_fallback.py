"""The kernels compiled with numba's reference counting (the fallback for a numba without
the private ``_nrt`` option) give the same numbers, bit for bit."""

import os
import subprocess
import sys
import textwrap

import numpy as np

from mpteleop.lwpr import _kernels

SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    from mpteleop.lwpr import LWPR, datasets
    from mpteleop.lwpr import _kernels
    rng, X, y, G, _ = datasets.cross_problem()
    m = LWPR()
    for _ in range(2):
        m.partial_fit(X, y)
        for i in range(50):
            m.update_one(X[i], y[i])
    out = np.concatenate([m.predict(G).ravel(), [m.predict_one(g) for g in G[:50]]])
    np.save(sys.argv[1], out)
    print(_kernels._NO_RC)
    """
)


def _run(path, **env):
    full = {**os.environ, **env}
    res = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(path)], env=full, capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    return np.load(path), res.stdout


def test_option_detection_matches_this_numba():
    from numba.core.cpu import CPUTargetOptions

    assert _kernels.nrt_option_available() == hasattr(CPUTargetOptions, "_nrt")


def test_reference_counted_kernels_give_identical_numbers(tmp_path):
    fast, opts = _run(tmp_path / "fast.npy")
    counted, opts_counted = _run(
        tmp_path / "counted.npy",
        MPTELEOP_LWPR_NRT="1",
        NUMBA_CACHE_DIR=str(tmp_path / "cache"),  # compiled afresh, ~30 s of CPU
    )
    assert "_nrt" not in opts_counted
    if _kernels.nrt_option_available():
        assert "'_nrt': False" in opts
    np.testing.assert_array_equal(fast, counted)
