"""The walking biped as a vehicle: one walking step per primitive.

At each step start (time τ) the vehicle reads the primitive active in the executed
trajectory at τ (its library index → heading command ψ; the stop and initial indices mean
ψ = 0: a walker cannot stop at once, it walks straight), computes the DLQR steering
``β_m = −K (z − z*)`` with the desired heading ``φ_d = φ + ψ`` and walks the step:

* ``model="full"``: the full hybrid simulation (:class:`~mpteleop.biped.simulate.Walker`);
* ``model="map"``: the tabulated step-to-step map of the full simulation
  (:mod:`mpteleop.biped.fastpath`), within the tolerance measured over a lap.

A step that falls raises :class:`BipedFell` (a
:class:`~mpteleop.vehicles.base.VehicleFailure`): the episode ends as failed with
``failure = "fell: <reason>"``. The observed state is the pelvis (base): position,
heading (unwrapped yaw), and their rates, interpolated along the step being walked; the
position is its ground projection (z = 0, the pelvis height is in ``extra["pelvis_z"]``).
A safety filter keeps each step's steering where the full simulation's step table
predicts a centre-of-pressure margin of at least 1 mm (see ``safety_margin``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from mpteleop.biped.fastpath import N_BASE, StepTable, base_path, quat_yaw
from mpteleop.biped.gait import HeadingController, reduced_state, sole_yaw
from mpteleop.biped.gait_library import GaitLibrary
from mpteleop.biped.library import spec_gait
from mpteleop.biped.model import load_g1, other
from mpteleop.biped.simulate import SimConfig, Walker, state_on_foot
from mpteleop.vehicles.base import VehicleFailure, VehicleState

MODELS = ("full", "map")


class BipedFell(VehicleFailure):
    """The walker fell (``reason`` as in :mod:`mpteleop.biped.simulate`)."""

    def __init__(self, reason: str) -> None:
        super().__init__("fell", reason)


def _yaw_rot(yaw: float) -> np.ndarray:
    """Rotation matrix (3, 3) of a yaw angle (rad) about z."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class BipedVehicle:
    """A G1-legged walker executing the gait library's steps.

    Parameters
    ----------
    library : GaitLibrary
        The gait library (its controller and, for ``model="map"``, its step table).
    model : {"map", "full"}, default="map"
        Step-to-step map (fast) or full hybrid simulation of every step.
    safety_margin : float or None, default=0.001
        Step safety filter, m: the DLQR steering β is replaced by the nearest β (of 41 in
        ``[−β_max, β_max]``) whose centre-of-pressure margin, predicted by the step table
        from the full simulation, is at least this; if none is, β is kept. None: off.
    """

    #: A step walks where it walks: the executed trajectory is re-seated at the pelvis.
    tracks_reference_pose = False

    def __init__(
        self, library: GaitLibrary, model: str = "map", safety_margin: float | None = 0.001
    ) -> None:
        if model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        if not isinstance(library, GaitLibrary):
            raise TypeError("a BipedVehicle needs a GaitLibrary")
        self.library = library
        self.model = model
        t = library.tables
        self.hc = HeadingController(t["xi_star"], t["A"], t["B"], t["K"], library.spec.beta_max)
        self.bm = load_g1(len(t["xi_star"]) // 2)  # the model the library was built on
        if model == "full":
            self.walker = Walker(self.bm, SimConfig(dt=library.spec.dt))
            self.gait = spec_gait(library.spec, self.bm)
        self.table = StepTable(t)
        if safety_margin is not None and not (np.isfinite(safety_margin) and safety_margin >= 0):
            raise ValueError(f"safety_margin must be >= 0 m or None, got {safety_margin}")
        self.safety_margin = safety_margin
        self._data = self.bm.data()
        self._ready = False

    # -- protocol -----------------------------------------------------------------------
    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Place the walker on the straight gait.

        Start on the straight gait (left foot down, just after a foot strike) with the
        pelvis at ``position`` (x, y used; m) heading ``yaw`` rad.
        """
        position = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(position)) or not np.isfinite(yaw):
            raise ValueError("start position and yaw must be finite")
        xi = self.hc.xi_star.copy()
        n = self.bm.n_joints
        q, _ = state_on_foot(self.bm, self._data, xi[:n], xi[n:], "left")
        rel = q[:2]  # pelvis in the sole frame (sole at the origin, zero yaw)
        rot = _yaw_rot(yaw)
        sole_xy = position[:2] - rot[:2, :2] @ rel
        self.sole = np.array([sole_xy[0], sole_xy[1], float(yaw)])  # x, y, yaw
        self.stance = "left"
        self.xi = xi
        self.gamma = 0.0
        oMc = pin.SE3(rot, np.array([sole_xy[0], sole_xy[1], 0.0]))
        self.q, self.v = state_on_foot(self.bm, self._data, xi[:n], xi[n:], "left", oMc)
        self.t_next = 0.0
        self.steps: list[dict] = []
        self.counts = {"steps": 0, "beta_saturated": 0, "beta_filtered": 0}
        self.min_margin = np.inf
        self._ready = True
        base = np.array([[*self.q[:3], quat_yaw(self.q[3:7])]])
        self._path_t = np.array([0.0])
        self._path = base
        return self._state_at(0.0)

    def step(self, t: float, dt: float, reference) -> VehicleState:
        """Walk until ``t + dt`` (s).

        steps starting in between read the command at their start time from ``reference`` (the
        executed trajectory, with primitive indices).
        """
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        if not hasattr(reference, "segments"):
            raise ValueError("the biped needs the executed trajectory (primitive indices)")
        end = t + dt
        while self.t_next <= end + 1e-12:
            self._take_step(self._psi_at(reference, self.t_next))
        return self._state_at(end)

    def diagnostics(self) -> dict[str, float]:
        """Steps walked, β saturations and safety-filter changes, step duration, margin."""
        d = [s["duration"] for s in self.steps]
        return {
            "steps": float(self.counts["steps"]),
            "beta_saturated": float(self.counts["beta_saturated"]),
            "beta_filtered": float(self.counts["beta_filtered"]),
            "mean_step_duration_s": float(np.mean(d)) if d else float("nan"),
            "min_cop_margin_m": float(self.min_margin) if self.model == "full" else float("nan"),
        }

    # -- internals ----------------------------------------------------------------------
    def _psi_at(self, reference, tau: float) -> float:
        index = -2
        for seg in reversed(reference.segments):
            if seg.state.t <= tau + 1e-12:
                index = seg.index
                break
        return float(self.library.psi[index]) if index >= 0 else 0.0

    def _take_step(self, psi: float) -> None:
        sigma = 1.0 if self.stance == "left" else -1.0
        raw = -float((self.hc.K @ np.concatenate([[-sigma * psi], self.xi - self.hc.xi_star]))[0])
        beta_m = float(np.clip(raw, -self.hc.beta_max, self.hc.beta_max))
        self.counts["beta_saturated"] += int(beta_m != raw)
        if self.safety_margin is not None:
            safe = self.table.safe_beta(self.gamma, beta_m, self.safety_margin)
            self.counts["beta_filtered"] += int(safe != beta_m)
            beta_m = safe
        t0 = self.t_next
        start_sole = self.sole.copy()
        if self.model == "full":
            duration, times, path = self._full_step(beta_m)
        else:
            duration, times, path = self._map_step(beta_m, sigma)
        self.counts["steps"] += 1
        self.steps.append(
            {
                "t0": t0,
                "duration": duration,
                "psi": psi,
                "beta_m": beta_m,
                "stance": self.stance,
                "sole": start_sole,  # stance sole of the step (x, y, yaw)
                "next_sole": self.sole.copy(),  # the sole it struck with
            }
        )
        self._path_t = t0 + times
        self._path = path
        self.t_next = t0 + duration
        self.stance = other(self.stance)
        self.gamma = beta_m

    def _full_step(self, beta_m: float):
        res = self.walker.step(self.q, self.v, self.stance, self.gait, beta_m)
        self.last_result = res
        if res.status != "ok":
            raise BipedFell(res.reason)
        self.min_margin = min(self.min_margin, res.min_cop_margin)
        new = res.next_stance_pose
        self.q, self.v = res.q, res.v
        self.xi = reduced_state(self.bm, res.q, res.v, other(self.stance))
        self.sole = np.array([new.translation[0], new.translation[1], sole_yaw(new)])
        path = base_path(self.bm, res)
        # keep the heading continuous across steps (yaw is not wrapped)
        path[:, 3] += 2 * np.pi * np.round((self._path[-1, 3] - path[0, 3]) / (2 * np.pi))
        times = np.linspace(0.0, res.duration, N_BASE)
        return res.duration, times, path

    def _map_step(self, beta_m: float, sigma: float):
        out = self.table(self.gamma, beta_m)
        if out["margin"] < 0:  # the full simulation of this step would tip the foot
            raise BipedFell("foot_tilt")
        x, y, yaw = self.sole
        c, s = np.cos(yaw), np.sin(yaw)
        base = out["base"].copy()
        bx, by = base[:, 0], sigma * base[:, 1]
        path = np.column_stack([x + c * bx - s * by, y + s * bx + c * by, base[:, 2]])
        path = np.column_stack([path, yaw + sigma * base[:, 3]])
        ox, oy = out["offset"][0], sigma * out["offset"][1]
        self.sole = np.array([x + c * ox - s * oy, y + s * ox + c * oy, yaw + sigma * out["dyaw"]])
        self.xi = out["xi"]
        times = np.linspace(0.0, out["duration"], N_BASE)
        return out["duration"], times, path

    def _state_at(self, tau: float) -> VehicleState:
        t, p = self._path_t, self._path
        if len(t) == 1:
            pos, vel, yaw, rate = p[0, :3].copy(), np.zeros(3), float(p[0, 3]), 0.0
        else:
            pos = np.array([np.interp(tau, t, p[:, k]) for k in range(3)])
            grad = np.gradient(p, t, axis=0)
            vel = np.array([np.interp(tau, t, grad[:, k]) for k in range(3)])
            yaw = float(np.interp(tau, t, p[:, 3]))
            rate = float(np.interp(tau, t, grad[:, 3]))
        height = float(pos[2])
        pos[2], vel[2] = 0.0, 0.0  # the walker's position is the pelvis's ground projection
        return VehicleState(tau, pos, vel, yaw, rate, {"stance": self.stance, "pelvis_z": height})


#: Inputs per walking step (the paper: at most 2 per step).
INPUTS_PER_STEP = 2
