"""IPOPT (through casadi) on a constraint problem whose functions are a simulation.

The objective and the constraint rows come from one call of ``at(x) -> (f, g)`` and their
Jacobians from ``jac(x) -> (∂f/∂x (n,), ∂g/∂x (m, n))`` (the gait optimisation's cached
forward differences); both are wrapped as ``casadi.Callback`` objects, so IPOPT's
interior-point iterations run on them with a limited-memory Hessian. A simulation that
fails returns NaN, which makes IPOPT cut its step back (a finite penalty would make the
problem look locally infeasible).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def minimise(
    at: Callable[[np.ndarray], tuple[float, np.ndarray]],
    jac: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    x0: np.ndarray,
    lower: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    max_iter: int,
    verbose: bool = False,
) -> tuple[np.ndarray, str]:
    """Minimise ``at(x)[0]`` subject to ``at(x)[1] ≥ lower`` and ``bounds[0] ≤ x ≤ bounds[1]``.

    ``x0`` (n,) is the start, ``lower`` (m,) the rows' lower bounds. Returns IPOPT's last
    iterate and its return status (e.g. ``"Solve_Succeeded"``,
    ``"Maximum_Iterations_Exceeded"``). ``verbose`` prints IPOPT's iteration table.
    """
    import casadi

    x0 = np.asarray(x0, dtype=float)
    n, m = len(x0), len(lower)
    if at(x0)[1].shape != (m,):
        raise ValueError(f"the rows at x0 have shape {at(x0)[1].shape}, lower has ({m},)")

    class Jacobian(casadi.Callback):  # type: ignore[misc]
        """(x, f, g) -> (∂f/∂x (1, n), ∂g/∂x (m, n)); f and g are casadi's nominal outputs."""

        def __init__(self, name: str, opts: dict) -> None:
            casadi.Callback.__init__(self)
            self.construct(name, opts)

        def get_n_in(self) -> int:
            return 3

        def get_n_out(self) -> int:
            return 2

        def get_sparsity_in(self, i: int):
            shapes = ((n, 1), (1, 1), (m, 1))  # x, then the nominal f and g
            return casadi.Sparsity.dense(*shapes[i])

        def get_sparsity_out(self, i: int):
            return casadi.Sparsity.dense(1, n) if i == 0 else casadi.Sparsity.dense(m, n)

        def eval(self, arg):
            jf, jg = jac(np.asarray(arg[0], dtype=float).ravel())
            return [casadi.DM(np.asarray(jf)[None, :]), casadi.DM(jg)]

    class Problem(casadi.Callback):  # type: ignore[misc]
        """x (n,) -> (f, g (m,))."""

        def __init__(self, name: str) -> None:
            casadi.Callback.__init__(self)
            self.construct(name, {})

        def get_n_in(self) -> int:
            return 1

        def get_n_out(self) -> int:
            return 2

        def get_sparsity_in(self, i: int):
            return casadi.Sparsity.dense(n, 1)

        def get_sparsity_out(self, i: int):
            return casadi.Sparsity.dense(1, 1) if i == 0 else casadi.Sparsity.dense(m, 1)

        def eval(self, arg):
            f, g = at(np.asarray(arg[0], dtype=float).ravel())
            return [casadi.DM(f), casadi.DM(g)]

        def has_jacobian(self) -> bool:
            return True

        def get_jacobian(self, name, inames, onames, opts):
            self._jacobian = Jacobian(name, opts)  # casadi keeps no reference of its own
            return self._jacobian

    problem = Problem("simulated")
    x = casadi.MX.sym("x", n)
    f, g = problem(x)
    options = {
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.max_iter": int(max_iter),
        "ipopt.tol": 1e-4,
        "ipopt.constr_viol_tol": 1e-5,
        "ipopt.mu_strategy": "adaptive",
        "ipopt.print_level": 5 if verbose else 0,
        "ipopt.sb": "yes",
        "print_time": False,
    }
    solver = casadi.nlpsol("ipopt", "ipopt", {"x": x, "f": f, "g": g}, options)
    out = solver(x0=x0, lbg=np.asarray(lower, float), ubg=np.inf, lbx=bounds[0], ubx=bounds[1])
    return np.asarray(out["x"], dtype=float).ravel(), str(solver.stats()["return_status"])
