"""Configuration of the intent model and the adaptive policy, with documented defaults."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from mpteleop.lwpr import PAPER_TABLE3

MODES = ("selective", "rolling", "global")
PENALTIES = {"paper": 1.0, "library": 1e-6}
PRIORS = ("tracked", "executed")
PRIOR_WIDTHS = ("scaled", "gain")
BAND_GATES = ("off", "reversion")
SAMPLINGS = ("systematic", "iid")
BASES = ("smoothness", "orthogonality", "time", "distance", "action", "change", "forecast")


def table3_lwpr(penalty: float = 1.0) -> dict:
    """LWPR parameters of the paper's Table 3 (others: the reference library defaults).

    ``init_D = 7``, ``init_alpha = 250``, ``w_gen = 0.3``, ``w_prune`` (w_cutoff) ``= 0.5``,
    ``meta = False``, ``penalty = 1.0``.
    """
    return {**PAPER_TABLE3, "penalty": penalty}


@dataclass(frozen=True)
class IntentConfig:
    """Parameters of the intent model (per input dimension) and of Algorithm 1.

    Distances on the action grid are in *grid steps* of each dimension, so one set of
    defaults serves every dimension whatever its unit.

    Parameters
    ----------
    prior : {"tracked", "executed"}, default="tracked"
        ``p(γ_{t+1} | γ_{t−m:t})`` of Eq. (10). ``tracked``: a Gaussian around the
        :class:`~mpteleop.intent.tracker.TrendTracker` forecast of the raw input one
        decision period ahead, with the forecast's own standard deviation (at least
        ``prior_min_steps``): the belief moves with the estimated rate of change of the
        intent instead of trailing it. ``executed``: a Gaussian of ``prior_std`` grid steps
        around the last executed action mixed with ``prior_uniform`` (the previous default).
    change_mass : float, default=0.12
        Share of the belief (``tracked`` prior) put on the candidates farther than
        ``change_threshold`` predictive standard deviations from the forecast, with density
        ∝ 1/distance (as many draws per octave of distance): a jump of intent finds an
        available primitive near it at its first input. Keeps ≥ 0.88 of the mass at the
        forecast (probe: mass within ±5 steps of a steady intent ≥ 0.8).
    process_noise : tuple of float, default=(0.1, 1e-5)
        Spectral densities (stick units²/s³) of the tracker's filters: 0.1 follows the
        probe's sine intent (acceleration amplitude 0.55 stick units/s²), 1e-5 averages a
        steady one; the better recent predictor forecasts.
    change_threshold : float, default=4.0
        Predictive standard deviations beyond which an input restarts the tracker (a change
        of intent; 6e-5 false alarms per input for Gaussian noise).
    noise_window : int, default=40
        Raw inputs of the tracker's noise estimate (second differences).
    noise_floor_steps : float, default=0.5
        Lower bound of the tracker's noise standard deviation, grid steps.
    tracker_discount : float, default=0.9
        Discount per input of the tracker filters' predictive log scores.
    tracker_margin : float, default=3.0
        Nats by which a tracker filter with more process noise must beat the steadiest
        one before it forecasts.
    prior_scale : float, default=0.3
        Standard deviation of the ``tracked`` prior as a multiple of the forecast's intent
        standard deviation. With systematic draws every candidate whose belief exceeds 1/K
        is offered, so the offered band around a Gaussian of std s is about ±2.4 s at
        K = N = 101; a band narrower than the forecast's own uncertainty clips more noise
        than it adds forecast error (measured on the probe's streams, docs/intent.md).
    prior_width : {"scaled", "gain"}, default="scaled"
        ``scaled``: the prior's std is ``prior_scale`` × the forecast's intent std.
        ``gain``: it is the spread of the tracker's own update of the intent by the next
        input, P / √(P + r) (P: intent variance, r: stick-noise variance), so the band
        narrows when the stick is noisy and opens when it is clean (the input then carries
        the intent). Measured without the reversion gate: on the probe's hand streams (the
        simulated operators' stick) it moves the executed ÷ direct intent error of the
        sine, steps and corners from 0.97–1.11 to 0.95–1.02 (small corrections unchanged,
        1.06–1.16), and costs on the white-noise streams (sine 0.84–0.94 instead of
        0.79–0.83; docs/intent.md).
    prior_min_steps : float, default=0.5
        Lower bound of the ``tracked`` prior's standard deviation, grid steps.
    band_gate : {"off", "reversion"}, default="reversion"
        ``reversion`` (``tracked`` prior only; the trend tracker's forecasts only: the path
        preview's forecast is judged by its own prequential fit): open the band towards
        the raw stick when the stick's deviations from the forecast persist instead of
        reverting (:class:`~mpteleop.intent.gate.ReversionGate`), using the readings and
        their times only. For each reading the gate keeps the clip the band would have
        applied and fits, with discounting, the share of it the stick reverts by its reading
        ``gate_horizon`` s later: β̂ ≈ 1 for white stick noise (the next reading comes
        back), ≤ 0 for a clean stick trailing a moving intent (the band clipped real
        movement). The opening ``g = clip((β_hi − β̂)/(β_hi − β_lo), 0, 1)`` mixes into the
        belief, with weight g, a uniform share on the ⌈g²K⌉ candidates nearest the forecast
        (the band widens contiguously; g = 1 offers the whole library: the raw stick
        passes). Probe (seeds 0–5, docs/intent.md): executed ÷ direct on the hand streams
        (means over the hands) from 0.97–1.15 to 0.94–1.00 (A, B, C, N2 1.00 ± 0.04), on
        the white-noise sine from 0.79–0.83 to 0.79–0.85; steps, constant and retention
        unchanged, linear ramp 0.53–0.69 → 0.56–0.70.
    gate_horizon : float, default=0.1
        s from a reading to the reading it is scored against: the first reading at least
        this much later (the next input at 10 Hz) and at most twice this later (pairs
        further apart are not scored: with readings sparser than that, the biped's every
        0.26 s for one, the gate stays at its prior, open, unless ``gate_sparse``). Longer
        horizons score the stick's lag, not its noise (measured: they do not separate a
        clean late stick from a noisy sine).
    gate_sparse : bool, default=False
        Pair readings sparser than ``gate_horizon`` with the next one: the window
        becomes twice the typical reading interval (the median of the last 5 intervals)
        once that exceeds 1.5 × the horizon (a pause longer than twice it is never
        bridged; at 10 Hz, jittered or not, nothing changes). Off: measured at 0.26 s on
        the probe (``--input-interval 0.26``), the band at the trend forecast is worse
        than the raw stick on every moving stream, and the gate, which then scores
        pairs, partly closes on the simulated hands' steps and small corrections (intent
        error up to 1.37 × direct), where it stays open without this (1.00).
    gate_discount : float, default=0.95
        Discount per scored pair of the gate's fit, in (0, 1].
    gate_reversion : tuple of float, default=(0.1, 0.3)
        (β_lo, β_hi): the gate is fully open at β̂ ≤ β_lo and closed at β̂ ≥ β_hi.
        Measured β̂ (5th–95th percentiles, probe, with (β_lo, β_hi) = (0, 0.4)):
        white-noise streams 0.31–1.21, the
        hands of A, B, C, N2 −0.46–0.32, N1's pulses 0.08–0.87 (the band helps them).
    gate_prior_weight : float, default=4.0
        Pseudo-evidence (grid steps²) of the gate's prior β₀.
    gate_cap_steps : float, default=3.0
        Each scored clip is one vote (the reverted share, bounded to [−1, 2]) weighted by
        its size squared up to this many grid steps: a jump of intent is one large clip
        that does not revert and must not outweigh the clips of the noise around it.
    gate_prior_reversion : float or None, default=None
        β₀; None: β_lo, the gate starts open (no restriction before the stick has shown
        that its deviations revert). β_hi starts with the band as it is without the gate
        (measured: white-noise sine as without the gate, hand steps and corners 1.01–1.03).
    sampling : {"systematic", "iid"}, default="systematic"
        Algorithm 1's K draws: ``iid`` with replacement (the paper), or systematic
        (one uniform offset, K evenly spaced quantiles of the belief: the same expected
        counts, lower variance, so a region of mass m always gets ⌊mK⌋ or ⌈mK⌉ draws).
    refresh_on_hold : bool, default=True
        At a tick without a new input, feed the held reading to the tracker and rebuild the
        available set for the next input from the state of that tick (no LWPR training).
        False: nothing changes between inputs (the previous default).
    mode : {"selective", "rolling", "global"}, default="global"
        ``rolling``: the queue of ``queue_length`` LWPR models of Sect. 3.2.2, the oldest
        predicts (time-varying intent); ``global``: one persistent model (single intent);
        ``selective`` (ours): global model + queue, the best recent predictor predicts.
    score_discount : float, default=0.7
        Discount of the predictive log score per input in ``selective`` mode (≈3 inputs
        of memory: a change of intent is noticed within a few inputs).
    switch_margin : float, default=2.0
        Nats of discounted log score by which a shorter-memory model must beat the
        longest-memory one before it predicts (guards against switching on noise).
    queue_length : int, default=10
        l, models in the rolling queue: the oldest has seen the last l inputs (1 s at
        10 Hz). In ``selective`` mode the queue supplies the short memories.
    window : int, default=5
        m, executed primitives in the history of the bases (0.5 s at 10 Hz).
    sigma_r : float, default=3.0
        Width (grid steps) of the training reward ``r_n = exp(−(a_n − u)²/(2σ_r²))``
        around the raw input u.
    likelihood_power : float, default=1.0
        β in ``ℓ_n = (max(R̂_n, 0) + likelihood_floor)^β``. With the ``tracked`` prior the
        width of the belief comes from the forecast, and β = 1 lets R̂ reweight it without
        overruling it: β = 30 made a wide, noisy R̂ bump over the forecast basis decide
        alone (probe: steady-intent belief mass near the intent 0.0 in some seeds). The
        ``selective`` and ``paper`` presets keep β = 30: with the prior at the executed
        action the belief changes behaviour only when narrower than the stick noise
        (R̂ ≈ noise + σ_r wide; β = 30 narrows it ≈5.5×; β = 4 gave executed/raw std 0.8).
    likelihood_floor : float, default=1e-3
        Added to the clipped reward before the power: candidates no field covers keep a
        small likelihood instead of zero.
    prior_std : float, default=10.0
        Std (grid steps) of the Gaussian prior around the last executed action
        ("drift" of the intent between inputs).
    prior_uniform : float, default=0.05
        Uniform share ρ mixed into the prior, so a jump of intent is never impossible.
    belief_floor : float, default=0.0
        Share of uniform mass mixed into the posterior (``selective``/``paper`` presets:
        0.002, so every primitive stays drawable). 0 with the ``tracked`` prior: a stray
        uniform draw between the band and the change region caught inputs 30 grid steps
        from a steady intent (probe: executed/raw std up to 0.67 with 0.002); a held or
        repeated input there moves the tracker, and the band with it, within a few ticks.
    bases : tuple of str, default=("forecast", "time", "distance")
        Bases to use where they apply (``time`` only on a v_x dimension, ``distance`` only
        with a reference path). ``forecast`` (the candidate's signed distance from the
        tracker's forecast, in predictive standard deviations) and ``action`` (the
        candidate's own action value) are our additions to Sect. 3.2.1. The hindsight
        bases ``smoothness`` and ``orthogonality`` are implemented but off by default:
        measured with them the belief was wider and wandered, and LWPR hit ``max_rfs``
        (their values move with the executed action, so the same candidate rarely maps to
        the same input twice); see docs/intent.md.
    n_samples : int or None, default=None
        K, draws with replacement in Algorithm 1; None means K = N (the paper's choice).
    smoothness_scale : float, default=0.2
        Stick units per feature unit of the smoothness basis (10 grid steps of a 101 grid).
    orthogonality_scale : float, default=0.02
        Feature unit of the bounded orthogonality basis ``1 − 1/ρ``.
    time_scale : float, default=5.0
        s/m per feature unit of the time basis (guarded at v_min = 0.05 m/s).
    distance_scale : float, default=0.05
        m² per feature unit of the distance basis (Eq. 14 area over the horizon).
    path_samples : int, default=10
        S, samples of each candidate path for the distance basis.
    feature_clip : float, default=10.0
        Features are clipped to [0, feature_clip] after scaling (bounded inputs for LWPR).
    held_input_steps : float or None, default=0.5
        (``selective``/``paper`` presets: 1.5.)
        A held stick (no new input event) farther than this many grid steps from the
        executed action, in any dimension, is treated as a repeated input at each tick:
        an operator holding the stick away from what executes is overriding the assistance
        (retention of control). None: held input never counts (strict ``a_{t+1} = a_t``).
        0.5 (half a step: the stick is on another grid value): with 1.5 a perfectly held
        stick after a jump could stay 1–1.5 steps from what executes for good (probe,
        held-stick steps: 2 of 38 never within one step).
    decision_period : float, default=0.1
        s between decisions assumed when the next candidates are evaluated (the input
        period at 10 Hz): candidates start from the reference state this much later.
    forecast_horizon : float or None, default=None
        s ahead of the last input at which the tracker forecasts the intent for the belief
        (None: ``decision_period``). Longer horizons compensate part of the operator's
        response lag on a smoothly turning intent and cost at corners and jumps (probe,
        hand-model streams, docs/intent.md): a trade, not a default.
    preview : bool, default=True
        Where the policy knows the path, forecast the yaw-rate input from the path ahead
        (:class:`~mpteleop.intent.preview.PreviewForecaster`: a least-squares fit, per
        operator and online, of the stick on the turn rates towards path points ahead and
        on the stick itself, at the delay that explains the stick best) instead of from the
        stick's own trend. No effect without a known path.
    preview_lookaheads : tuple of float, default=(0.4, 0.8, 1.2, 1.6, 2.0)
        Look-ahead distances of the preview features, m (> 0): 0.8–4 s of preview at
        0.5 m/s, the range of human steering preview (pure-pursuit and two-point models).
    preview_lags : tuple of float, default=(0.1, 0.2, 0.3, 0.4, 0.5)
        Candidate delays of the stick behind the path, s (> 0): visual-motor delay
        0.14–0.25 s plus intermittent correction.
    preview_forgetting : float, default=0.995
        Forgetting factor per reading of the preview fits, in (0, 1] (half-life ≈ 14 s at
        10 Hz).
    preview_min_readings : int, default=50
        Readings (5 s at 10 Hz) before the preview forecasts; the trend tracker until then.
    max_rfs : int, default=200
        Upper bound on receptive fields per LWPR model (a drifting input once
        created one field per sample).
    lwpr : dict
        LWPR parameters; default ``{}``: the reference library defaults. The paper's
        Table 3 (:func:`table3_lwpr`) is available but measured worse here: with
        ``w_gen = 0.3`` and ``w_prune = 0.5`` two neighbouring fields overlap above 0.5 at
        their midpoint, so fields are pruned and re-created every step (≈460 prunings in 30
        inputs) and the model forgets; with pruning off, ``penalty = 1.0`` widens the
        fields and the belief (executed/raw std ≈ 0.8 instead of 0.45).
    """

    prior: str = "tracked"
    change_mass: float = 0.12
    process_noise: tuple[float, ...] = (0.1, 1e-5)
    change_threshold: float = 4.0
    noise_window: int = 40
    noise_floor_steps: float = 0.5
    tracker_discount: float = 0.9
    tracker_margin: float = 3.0
    prior_scale: float = 0.3
    prior_width: str = "scaled"
    prior_min_steps: float = 0.5
    band_gate: str = "reversion"
    gate_horizon: float = 0.1
    gate_sparse: bool = False
    gate_discount: float = 0.95
    gate_reversion: tuple[float, ...] = (0.1, 0.3)
    gate_prior_weight: float = 4.0
    gate_cap_steps: float = 3.0
    gate_prior_reversion: float | None = None
    sampling: str = "systematic"
    refresh_on_hold: bool = True
    mode: str = "global"
    score_discount: float = 0.7
    switch_margin: float = 2.0
    queue_length: int = 10
    window: int = 5
    sigma_r: float = 3.0
    likelihood_power: float = 1.0
    likelihood_floor: float = 1e-3
    prior_std: float = 10.0
    prior_uniform: float = 0.05
    belief_floor: float = 0.0
    bases: tuple[str, ...] = ("forecast", "time", "distance")
    n_samples: int | None = None
    smoothness_scale: float = 0.2
    orthogonality_scale: float = 0.02
    time_scale: float = 5.0
    distance_scale: float = 0.05
    path_samples: int = 10
    feature_clip: float = 10.0
    held_input_steps: float | None = 0.5
    decision_period: float = 0.1
    forecast_horizon: float | None = None
    preview: bool = True
    preview_lookaheads: tuple[float, ...] = (0.4, 0.8, 1.2, 1.6, 2.0)
    preview_lags: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5)
    preview_forgetting: float = 0.995
    preview_min_readings: int = 50
    max_rfs: int = 200
    lwpr: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.prior_width not in PRIOR_WIDTHS:
            raise ValueError(f"prior_width must be one of {PRIOR_WIDTHS}, got {self.prior_width!r}")
        if self.band_gate not in BAND_GATES:
            raise ValueError(f"band_gate must be one of {BAND_GATES}, got {self.band_gate!r}")
        gr = tuple(self.gate_reversion) if isinstance(self.gate_reversion, (list, tuple)) else ()
        if (
            len(gr) != 2
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in gr)
            or not (np.isfinite(gr[0]) and np.isfinite(gr[1]) and gr[0] < gr[1])
        ):
            raise ValueError(
                f"gate_reversion must be two finite numbers lo < hi, got {self.gate_reversion!r}"
            )
        object.__setattr__(self, "gate_reversion", (float(gr[0]), float(gr[1])))
        gd = self.gate_discount
        if isinstance(gd, bool) or not (isinstance(gd, (int, float)) and 0.0 < gd <= 1.0):
            raise ValueError(f"gate_discount must be in (0, 1], got {gd!r}")
        gp = self.gate_prior_reversion
        if gp is not None and not (
            isinstance(gp, (int, float)) and not isinstance(gp, bool) and np.isfinite(gp)
        ):
            raise ValueError(f"gate_prior_reversion must be None or finite, got {gp!r}")
        gw = self.gate_prior_weight
        if isinstance(gw, bool) or not (
            isinstance(gw, (int, float)) and np.isfinite(gw) and gw >= 0
        ):
            raise ValueError(f"gate_prior_weight must be a finite number >= 0, got {gw!r}")
        if self.prior not in PRIORS:
            raise ValueError(f"prior must be one of {PRIORS}, got {self.prior!r}")
        if self.sampling not in SAMPLINGS:
            raise ValueError(f"sampling must be one of {SAMPLINGS}, got {self.sampling!r}")
        if not isinstance(self.gate_sparse, bool):
            raise ValueError(f"gate_sparse must be a bool, got {self.gate_sparse!r}")  # noqa: TRY004
        if not isinstance(self.refresh_on_hold, bool):
            raise ValueError(f"refresh_on_hold must be a bool, got {self.refresh_on_hold!r}")  # noqa: TRY004
        pn = tuple(self.process_noise) if isinstance(self.process_noise, (list, tuple)) else ()
        if not pn or any(
            isinstance(q, bool)
            or not isinstance(q, (int, float))
            or not (np.isfinite(q) and q >= 0)
            for q in pn
        ):
            raise ValueError(
                "process_noise must be a non-empty tuple of numbers >= 0, "
                f"got {self.process_noise!r}"
            )
        object.__setattr__(self, "process_noise", tuple(float(q) for q in pn))
        if not isinstance(self.preview, bool):
            raise ValueError(f"preview must be a bool, got {self.preview!r}")  # noqa: TRY004
        for name in ("preview_lookaheads", "preview_lags"):
            v = getattr(self, name)
            vals = tuple(v) if isinstance(v, (list, tuple)) else ()
            if not vals or any(
                isinstance(x, bool)
                or not isinstance(x, (int, float))
                or not (np.isfinite(x) and x > 0)
                for x in vals
            ):
                raise ValueError(f"{name} must be a non-empty tuple of numbers > 0, got {v!r}")
            object.__setattr__(self, name, tuple(float(x) for x in vals))
        pf = self.preview_forgetting
        if not (isinstance(pf, (int, float)) and 0.0 < pf <= 1.0):
            raise ValueError(f"preview_forgetting must be in (0, 1], got {pf!r}")
        ints = {
            "queue_length": 1,
            "window": 1,
            "path_samples": 2,
            "max_rfs": 1,
            "noise_window": 4,
            "preview_min_readings": 1,
        }
        for name, low in ints.items():
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        if self.n_samples is not None and (
            not isinstance(self.n_samples, (int, np.integer)) or self.n_samples < 1
        ):
            raise ValueError(f"n_samples must be None or an integer >= 1, got {self.n_samples!r}")
        positive = (
            "sigma_r",
            "likelihood_power",
            "likelihood_floor",
            "prior_std",
            "smoothness_scale",
            "orthogonality_scale",
            "time_scale",
            "distance_scale",
            "feature_clip",
            "decision_period",
            "switch_margin",
            "change_threshold",
            "noise_floor_steps",
            "prior_min_steps",
            "prior_scale",
            "gate_horizon",
            "gate_cap_steps",
        )
        if not (isinstance(self.tracker_margin, (int, float)) and self.tracker_margin >= 0):
            raise ValueError(f"tracker_margin must be >= 0, got {self.tracker_margin!r}")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        fh = self.forecast_horizon
        if fh is not None and not (
            isinstance(fh, (int, float)) and not isinstance(fh, bool) and np.isfinite(fh) and fh > 0
        ):
            raise ValueError(f"forecast_horizon must be None or a finite number > 0, got {fh!r}")
        if self.held_input_steps is not None and not self.held_input_steps > 0:
            raise ValueError(f"held_input_steps must be None or > 0, got {self.held_input_steps}")
        for name in (
            "prior_uniform",
            "belief_floor",
            "score_discount",
            "change_mass",
            "tracker_discount",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} must be in [0, 1], got {v!r}")
        known = BASES
        bad = [b for b in self.bases if b not in known]
        if bad or not self.bases:
            raise ValueError(f"bases must be a non-empty subset of {known}, got {self.bases!r}")
        object.__setattr__(self, "bases", tuple(self.bases))
        if not isinstance(self.lwpr, dict):
            raise ValueError("lwpr must be a dict of LWPR parameters")
        from mpteleop.lwpr import LWPR

        try:  # validate the LWPR parameters now, not at the first update
            LWPR(**self.lwpr, max_rfs=self.max_rfs).partial_fit(np.zeros((1, 2)), np.zeros(1))
        except TypeError as exc:
            raise ValueError(f"invalid LWPR parameter: {exc}") from None

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the configuration fields, in declaration order."""
        return tuple(f.name for f in fields(cls))

    @property
    def horizon(self) -> float:
        """Forecast horizon of the belief, s (``forecast_horizon`` or ``decision_period``)."""
        return self.decision_period if self.forecast_horizon is None else self.forecast_horizon


#: The previous default (selective LWPR pool, action basis, prior at the executed action,
#: i.i.d. draws): steady intents are smoothed, a moving intent is trailed.
SELECTIVE = {
    "preview": False,
    "band_gate": "off",
    "likelihood_power": 30.0,
    "held_input_steps": 1.5,
    "belief_floor": 0.002,
    "prior": "executed",
    "change_mass": 0.0,
    "sampling": "iid",
    "refresh_on_hold": False,
    "mode": "selective",
    "bases": ("time", "distance", "action"),
}

#: The paper's configuration: its bases (Sect. 3.2.1), Table 3 as printed, the rolling
#: queue of Sect. 3.2.2, i.i.d. draws (Algorithm 1). Not stated in the paper and kept from
#: ours: β, σ_r, the prior around the executed action, the queue length l = 10, m = 5.
PAPER = {
    "preview": False,
    "band_gate": "off",
    "likelihood_power": 30.0,
    "held_input_steps": 1.5,
    "belief_floor": 0.002,
    "prior": "executed",
    "change_mass": 0.0,
    "sampling": "iid",
    "refresh_on_hold": False,
    "mode": "rolling",
    "bases": ("smoothness", "orthogonality", "time", "distance"),
}

#: Named configurations (``intent_preset``).
PRESET_NAMES = ("anticipating", "selective", "paper")


def intent_preset(name: str, **changes) -> IntentConfig:
    """A named intent configuration.

    ``anticipating`` (the default), ``selective`` (the previous default) or ``paper`` (its
    bases, Table 3 LWPR as printed, rolling queue); ``changes`` override fields.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones).
    """
    if name == "anticipating":
        base: dict = {}
    elif name == "selective":
        base = dict(SELECTIVE)
    elif name == "paper":
        base = dict(PAPER, lwpr=table3_lwpr())
    else:
        raise ValueError(f"unknown intent preset {name!r}; valid: {', '.join(PRESET_NAMES)}")
    base.update(changes)
    return IntentConfig(**base)
