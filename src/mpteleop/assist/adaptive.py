"""Adaptive assistance (Sect. 3.3, Algorithm 1): subsample the library by the belief.

At each new input u_t:

1. **select** γ_t: the primitive of the available set Γ̄_t nearest to u_t (Eq. 16);
2. **learn**: every dimension's reward model is trained on (features of the candidates
   offered at the previous decision, targets around the *raw* input u_t);
3. **record** γ_t and its end point γ_t(T) in the executed history;
4. **predict**: features of the next candidates (from the reference one decision period
   ahead) → R̂ → belief w per dimension (Eq. 10);
5. **subsample**: K draws with replacement per dimension; Γ̄_{t+1} is the product of the
   distinct draws (a 101³ library costs 3 × 101 evaluations, not 10⁶).

Before the first input there is no evidence, so Γ̄_1 is the whole library.

Where the path is known (``reference_path``) and ``IntentConfig.preview.enabled`` is on, every
reading of the steering axis (a yaw rate ``omega``, or a walker's heading per step ``psi``,
:func:`steering_axis`) also goes to a
:class:`~mpteleop.intent.preview.PreviewForecaster`, and once it has learnt how this
operator's stick answers the path ahead, its forecast replaces the trend tracker's on that
axis (the belief's centre, spread and change region; the forecast basis). Where no path is
known but a map is (``world``) and ``IntentConfig.free_space.enabled`` is on, the same
forecaster is fed the turn rates towards the free-space centreline ahead
(:class:`~mpteleop.intent.free_space.FreeSpacePreview`) instead.

No new input: the executed action is kept (a_{t+1} = a_t) — unless the operator holds the
stick more than ``sampling.held_input_steps`` grid steps away from the executed action,
which counts as a repeated input at each tick (see :class:`~mpteleop.intent.IntentConfig`). With
``sampling.refresh_on_hold`` (default) the held reading still goes to each dimension's tracker and
Γ̄_{t+1} is rebuilt from the tick's state (steps 4–5, no training), so the set offered at
the next input is forecast from the latest reading, not from the last input event.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

from mpteleop.assist.base import PolicyContext, Selection
from mpteleop.assist.selector import select_in_mask, select_in_set, select_per_axis
from mpteleop.intent.belief import draw
from mpteleop.intent.config import IntentConfig
from mpteleop.intent.features import CandidateGeometry, active_bases, feature_matrix
from mpteleop.intent.free_space import FreeSpacePreview
from mpteleop.intent.model import DimensionIntent
from mpteleop.intent.preview import PreviewForecaster, forecaster_for, preview_features
from mpteleop.primitives.kinematics import advance, evaluate
from mpteleop.primitives.library import PrimitiveLibrary


def steering_axis(library) -> tuple[int | None, float]:
    """The axis the path preview forecasts, and the turn rate of its full stick (rad/s).

    A yaw-rate axis ``omega`` (its largest |value|), else a heading-per-step axis ``psi``
    (a walking step's heading command; the turn rate of its step at the largest |ψ|, from
    the library's unicycle ``commands``, as a simulated walker's stick is scaled). None and
    1.0 without either.
    """
    names = library.space.names
    if "omega" in names:
        d = names.index("omega")
        return d, float(np.max(np.abs(library.space.grids[d].values)))
    if "psi" in names and library.space.ndim == 1:
        return 0, float(np.max(np.abs(library.commands()[:, 1])))
    return None, 1.0


class AdaptivePolicy:
    """The paper's adaptive teleoperation policy.

    Parameters
    ----------
    config : IntentConfig, optional
    reference_path : path-like, optional
        Known path (``project(points, s_hint=None, window=None) -> (s, dist)`` and
        ``point_at(s)``, e.g. :class:`mpteleop.scenarios.Path`); turns on the distance basis.
    world : object, optional
        Holds the current map as ``world.grid`` (e.g. the :class:`~mpteleop.world.Pruner`
        of a safety layer): with ``free_space.enabled`` and no ``reference_path``, the
        preview follows the free-space centreline ahead.
    record_belief : bool, default=True
        Put the full belief (N,) of each dimension into the selection info.

    Attributes
    ----------
    dims : list of DimensionIntent
    available : list of ndarray
        Per-dimension grid indices of the available set Γ̄.
    defer_update : bool
        False (default): :meth:`select` runs Algorithm 1 whole. True: it returns once the
        primitive is selected (step 1) and leaves steps 2–5 to :meth:`finish`, which
        the next call (or reading :attr:`available`) runs first; the results are the
        same. A driver that must act on the selection at once (the ROS 2 node
        publishes the command) calls :meth:`finish` after acting. The selection's
        ``info`` is filled in place when the work is done.
    """

    name = "adaptive"

    def __init__(
        self,
        config: IntentConfig | None = None,
        reference_path=None,
        record_belief: bool = True,
        world=None,
    ) -> None:
        self.config = config or IntentConfig()
        self.reference_path = reference_path
        self.world = world
        self.record_belief = record_belief
        self.defer_update = False
        self.library: PrimitiveLibrary | None = None
        self._pending: tuple | None = None
        self._available: list[np.ndarray] = []

    @property
    def available(self) -> list[np.ndarray]:
        """Per-dimension grid indices of the set offered next (deferred work done first)."""
        self.finish()
        return self._available

    @available.setter
    def available(self, value: list[np.ndarray]) -> None:
        self._available = value

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Start an episode on ``library``: fresh intent models, no history.

        ``seed`` seeds the subsampling draws. Before the first input the whole library is
        available.
        """
        cfg = self.config
        self._pending = None
        self.library = library
        self.rng = np.random.default_rng(seed)
        self.dims = [DimensionIntent(g, cfg) for g in library.space.grids]
        self._names = [
            active_bases(
                cfg.features.bases,
                g.name == "v_x",
                self.reference_path is not None,
                self.world is not None,
            )
            for g in library.space.grids
        ]
        # no evidence yet: the whole library is available for the first input (drawing K
        # from the uniform belief would refuse ≈37 % of the grid to the very first input)
        self.available = [np.arange(g.n) for g in library.space.grids]
        self._actions: deque[np.ndarray] = deque(maxlen=cfg.features.window + 1)
        self._points: deque[np.ndarray] = deque(maxlen=cfg.features.window + 1)
        self._last_multi: np.ndarray | None = None
        self._s_hint: float | None = None
        self._preview_hint: float | None = None
        self._forecast_source = "trend"
        self._preview_axis, self._omega_max = steering_axis(library)
        self.preview: PreviewForecaster | None = None
        self.free_space: FreeSpacePreview | None = None
        known = cfg.preview.enabled and self.reference_path is not None
        mapped = cfg.free_space.enabled and self.reference_path is None and self.world is not None
        if (known or mapped) and self._preview_axis is not None:
            grid = library.space.grids[self._preview_axis]
            self.preview = forecaster_for(cfg, grid.normalized_step)
            if mapped:
                self.free_space = FreeSpacePreview(
                    self.world, cfg.preview.lookaheads, cfg.free_space
                )

    def resume(self, library: PrimitiveLibrary) -> None:
        """Start a new episode on the same ``library`` keeping what was learnt.

        The intent models, the belief, the draws' generator and the available set carry
        over; the executed history (the bases' window, the path hints) starts empty, as the
        new episode starts at rest wherever the robot now is.
        """
        if self.library is not library:
            self.reset(library)
            return
        self.finish()
        self._actions.clear()
        self._points.clear()
        self._last_multi = None
        self._s_hint = None
        self._preview_hint = None

    def _draw(self, w: np.ndarray) -> np.ndarray:
        k = self.config.sampling.n_samples or w.shape[0]
        return draw(w, k, self.rng, self.config.sampling.method)

    def _overriding(self, stick: np.ndarray, current: int, space) -> bool:
        """Whether a held stick is far enough from the executed action to count as input."""
        limit = self.config.sampling.held_input_steps
        if limit is None or current < 0:
            return False
        executed = space.normalized(current)[0]
        steps = np.array([max(g.normalized_step, 1e-12) for g in space.grids])
        return bool(np.any(np.abs(stick - executed) / steps > limit))

    def select(self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext):
        """Select the primitive for ``stick`` (q,) and subsample the next available set.

        Runs Algorithm 1 (select, learn, record, predict, subsample) on a new input, or on a
        held stick more than ``sampling.held_input_steps`` grid steps away from the executed
        action; otherwise returns None (keep the current primitive).

        Returns
        -------
        Selection or None
            The available primitive nearest to ``stick`` (flat index), the set offered (flat
            indices for a 1-D space, else None) and its size. ``info`` holds the belief
            mean and variance per dimension (stick units), the sizes of the next available
            set, the receptive fields of the predicting models, the number of fallbacks
            (non-finite predictions), the timing of each stage (s), with ``gate.kind`` on the
            gate's opening and reversion estimate per dimension and, with
            ``record_belief``, the belief and the predicted reward (N,) of each dimension.
        """
        self.finish()
        lib = context.library
        space = lib.space
        if self.preview is not None:
            self._observe_preview(t, stick, context)
        if not new_input and not self._overriding(stick, context.current_index, space):
            if self.config.sampling.refresh_on_hold and self._last_multi is not None:
                self._refresh(t, stick, context)
            return None
        timing = {}
        t0 = time.perf_counter()
        offered = [a.copy() for a in self.available]
        safe_offered = self._safe_offered(space, offered, context.allowed)
        if safe_offered is None:
            index = select_per_axis(space, stick, self.available)
        elif space.ndim == 1:
            index = select_in_set(space, stick, safe_offered)
        else:
            index = select_in_mask(space, stick, safe_offered)
        timing["select"] = time.perf_counter() - t0
        info: dict[str, object] = {"timing": timing}
        work = (t, np.array(stick, dtype=float), context, index, timing, info)
        if self.defer_update:
            self._pending = work
        else:
            self._learn(*work)
        n_offered = int(np.prod([a.size for a in offered]))
        if safe_offered is not None and space.ndim == 1:
            return Selection(index, safe_offered, int(safe_offered.size), info)
        if safe_offered is not None:
            return Selection(index, None, int(np.count_nonzero(safe_offered)), info)
        candidates = space.ravel(offered[0][:, None]) if space.ndim == 1 else None
        return Selection(index, candidates, n_offered, info)

    @property
    def pending(self) -> bool:
        """Whether a deferred :meth:`select` left work for :meth:`finish`."""
        return self._pending is not None

    def finish(self) -> None:
        """Run the work a deferred :meth:`select` left (nothing if there is none)."""
        work, self._pending = self._pending, None
        if work is not None:
            self._learn(*work)

    def _learn(self, t, stick, context, index, timing, info) -> None:
        """Steps 2–5 of a new input: learn, record, predict, subsample; fills ``info``."""
        lib = context.library
        space = lib.space
        t1 = time.perf_counter()
        for d, dim in enumerate(self.dims):
            dim.update(float(stick[d]), t)
        t2 = time.perf_counter()
        timing["lwpr_update"] = t2 - t1

        tau = lib.transition_time
        now = advance(context.state, 0.0, tau, lib.commands(index)[0])
        end = evaluate(now, None, np.array([lib.duration]), tau, order=0)["x"][0, 0]
        multi = space.unravel(index)[0]
        self._last_multi = multi
        self._actions.append(space.normalized(index)[0])
        self._points.append(end)
        nxt = advance(now, self.config.sampling.decision_period, tau)
        forecasts = self._forecasts(nxt, stick)
        features = [self._features(lib, nxt, multi, d, forecasts[d]) for d in range(space.ndim)]
        t3 = time.perf_counter()
        timing["bases"] = t3 - t2

        for d, dim in enumerate(self.dims):
            dim.predict(features[d], int(multi[d]), forecasts[d])
        t4 = time.perf_counter()
        timing["predict_belief"] = t4 - t3

        self.available = self._draw_all(context.allowed, space, multi)
        t5 = time.perf_counter()
        timing["subsample"] = t5 - t4

        moments = [dim.moments() for dim in self.dims]
        info |= {
            "preview_lag": None if self.preview is None else self.preview.lag,
            "forecast_source": self._forecast_source,
            "belief_mean": np.array([m[0] for m in moments]),
            "belief_var": np.array([m[1] for m in moments]),
            "n_available_next": np.array([a.size for a in self.available]),
            "n_rfs": np.array([dim.reward.n_rfs for dim in self.dims]),
            "fallbacks": int(sum(dim.fallbacks for dim in self.dims)),
            "timing": timing,
        }
        if forecasts[0] is not None:
            info["forecast_mean"] = np.array([f.mean for f in forecasts])
            info["forecast_std"] = np.array([np.sqrt(f.intent_var) for f in forecasts])
            info["forecast_predictive_std"] = np.array(
                [np.sqrt(f.predictive_var) for f in forecasts]
            )
            info["changes"] = int(sum(dim.tracker.changes for dim in self.dims))
            if self.config.gate.kind != "off":
                info["gate_opening"] = np.array([dim.gate_opening for dim in self.dims])
                info["gate_reversion"] = np.array(
                    [np.nan if dim.gate is None else dim.gate.reversion for dim in self.dims]
                )
        if self.record_belief:
            info["belief"] = [dim.w.copy() for dim in self.dims]
            info["predicted_reward"] = [dim.predicted_reward.copy() for dim in self.dims]

    def _safe_offered(self, space, offered: list[np.ndarray], allowed) -> np.ndarray | None:
        """The offered set that ``allowed`` (N,) keeps (None: no pruning).

        Flat indices for a one-axis space; with more axes a mask (N,) (the product of
        the offered values per axis, up to the whole library). When pruning leaves none
        of the offered set, every allowed primitive is offered; when nothing is allowed,
        the offered set is returned as is (the safety layer then stops).
        """
        if allowed is None:
            return None
        if space.ndim > 1:
            mask = np.zeros(space.shape, bool)
            mask[np.ix_(*offered)] = True
            kept = mask.reshape(-1) & allowed
            if kept.any():
                return kept
            return allowed if allowed.any() else mask.reshape(-1)
        grids = np.meshgrid(*offered, indexing="ij")
        flat = space.ravel(np.stack([g.ravel() for g in grids], axis=1))
        kept = flat[allowed[flat]]
        if kept.size:
            return kept
        return np.flatnonzero(allowed) if allowed.any() else flat

    def _draw_all(self, allowed, space, multi) -> list[np.ndarray]:
        """The next available set per dimension, drawn from the belief.

        Under a safety layer the belief is restricted to the primitives ``allowed`` (N,)
        now, so the draws land on safe primitives. With several axes, dimension d's
        belief scores the primitives that vary d with the other axes at the executed
        ``multi`` (its features'), and is restricted to the allowed ones among those; if
        none is allowed, to the values of d that some allowed primitive has; if no
        primitive is allowed at all, it is not restricted (the safety layer stops).
        """
        if allowed is None:
            return [self._draw(dim.w) for dim in self.dims]
        if len(self.dims) == 1:
            w = self.dims[0].w * allowed
            return [self._draw(w if w.sum() > 0 else self.dims[0].w)]
        cube = allowed.reshape(space.shape)
        out = []
        for d, dim in enumerate(self.dims):
            line = tuple(slice(None) if k == d else int(m) for k, m in enumerate(multi))
            keep = cube[line]
            if not keep.any():
                others = tuple(k for k in range(space.ndim) if k != d)
                keep = cube.any(axis=others)
            w = dim.w * keep
            out.append(self._draw(w if w.sum() > 0 else dim.w))
        return out

    def _refresh(self, t: float, stick: np.ndarray, context: PolicyContext) -> None:
        """Handle a tick without a new input.

        The held reading goes to the trackers, and the available set for the next input is
        rebuilt from this tick's state.
        """
        lib = context.library
        for d, dim in enumerate(self.dims):
            dim.observe(t, float(stick[d]))
        multi = self._last_multi
        assert multi is not None  # refreshed only after a first input
        nxt = advance(context.state, self.config.sampling.decision_period, lib.transition_time)
        forecasts = self._forecasts(nxt, stick)
        for d, dim in enumerate(self.dims):
            fc = forecasts[d]
            dim.predict(self._features(lib, nxt, multi, d, fc), int(multi[d]), fc)
        self.available = self._draw_all(context.allowed, lib.space, multi)

    def _preview_features(self, state, track: bool) -> np.ndarray | None:
        """Preview features of ``state`` (see :func:`preview_features`); None without a map.

        ``track``: keep its projection as the hint of the next one.
        """
        if self.free_space is not None:
            return self.free_space.features(
                state.position, float(state.yaw), float(state.command[0]), self._omega_max
            )
        f, s = preview_features(
            self.reference_path,
            state.position,
            float(state.yaw),
            float(state.command[0]),
            self.config.preview.lookaheads,
            self._omega_max,
            self._preview_hint,
        )
        if track:
            self._preview_hint = s
        return f

    def _observe_preview(self, t: float, stick: np.ndarray, context: PolicyContext) -> None:
        """Feed every reading of the steering axis to the preview forecaster."""
        d, preview = self._preview_axis, self.preview
        assert d is not None and preview is not None
        if np.isfinite(stick[d]):
            features = self._preview_features(context.state, True)
            if features is not None:
                preview.observe(t, float(stick[d]), features)

    def _forecasts(self, nxt, stick: np.ndarray) -> list:
        """Each dimension's forecast for the next input.

        The preview's on its axis once it forecasts; the trend tracker's elsewhere and before.
        """
        d, preview = self._preview_axis, self.preview
        self._forecast_source = "trend"
        out: list = [None] * len(self.dims)
        if preview is not None and d is not None and self.dims[d].tracker.started:
            features = self._preview_features(nxt, False)
            if features is not None:
                out[d] = preview.forecast(features, float(stick[d]))
            if out[d] is not None:
                self._forecast_source = "preview" if self.free_space is None else "free_space"
        # the trend tracker's forecast (pure) only where the preview gives none
        for i, dim in enumerate(self.dims):
            if out[i] is None:
                out[i] = dim.next_forecast(self.config.horizon)
        return out

    def _features(
        self, lib: PrimitiveLibrary, state, multi: np.ndarray, d: int, forecast=None
    ) -> np.ndarray:
        """Features (N_d, Q) of the candidates varying dimension d, others at ``multi``."""
        space = lib.space
        grid = space.grids[d]
        cand = np.repeat(multi[None, :], grid.n, axis=0)
        cand[:, d] = np.arange(grid.n)
        flat = space.ravel(cand)
        names = self._names[d]
        use_path = "distance" in names
        use_map = "clearance" in names
        times = (
            np.linspace(0.0, lib.duration, self.config.features.path_samples)
            if use_path or use_map
            else np.array([lib.duration])
        )
        # candidate geometry only for the bases that use it (orthogonality: end points;
        # distance, clearance: sampled paths); the forecast, action and time bases need none
        need_geometry = use_path or use_map or "orthogonality" in names
        out = lib.evaluate(state, flat, times, order=0) if need_geometry else None
        reference = self._reference(state, times) if use_path else None
        clearance = None
        if use_map and out is not None:
            world_map = getattr(self.world, "grid", None)
            clearance = (
                np.zeros(len(flat))
                if world_map is None
                else world_map.clearance(out["x"]).min(axis=1)
            )
        geometry = CandidateGeometry(
            actions=grid.normalized_values,
            end_points=out["x"][:, -1] if out is not None else None,
            # forward speeds only for the time basis (a command lookup per candidate set)
            v_x=lib.commands(flat)[:, 0] if "time" in names else np.zeros(grid.n),
            paths=out["x"] if use_path and out is not None else None,
            reference=reference,
            forecast=None
            if forecast is None
            else (forecast.mean, float(np.sqrt(forecast.predictive_var))),
            clearance=clearance,
        )
        hist_a = np.array([a[d] for a in self._actions])
        hist_p = np.array(self._points)
        return feature_matrix(names, self.config.features, hist_a, hist_p, geometry)

    def _reference(self, state, times: np.ndarray) -> np.ndarray:
        """The reference stretch matching the candidates' samples.

        It starts at the projection of the start point and is sampled at the arc lengths the
        current speed covers at ``times``.
        """
        path = self.reference_path
        if self._s_hint is None:
            s, _ = path.project(state.position[None])
        else:
            s, _ = path.project(state.position[None], s_hint=self._s_hint, window=2.0)
        self._s_hint = float(s[0])
        speed = max(abs(float(state.command[0])), 0.05)
        return np.asarray(path.point_at(self._s_hint + speed * times)).reshape(-1, 3)
