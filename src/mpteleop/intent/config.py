"""Configuration of the intent model and the adaptive policy, with documented defaults."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from mpteleop.lwpr import PAPER_TABLE3

MODES = ("selective", "rolling", "global")
PENALTIES = {"paper": 1.0, "library": 1e-6}


def table3_lwpr(penalty: float = 1.0) -> dict:
    """LWPR parameters of the paper's Table 3 (others: the library defaults, DESIGN §8).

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
    mode : {"selective", "rolling", "global"}, default="selective"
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
    likelihood_power : float, default=30.0
        β in ``ℓ_n = (max(R̂_n, 0) + likelihood_floor)^β``: sharpens the predicted reward.
        The belief changes behaviour only when narrower than the operator's stick noise
        (DESIGN §10): R̂ is about as wide as the noise plus σ_r, and β = 30 narrows a
        Gaussian-shaped R̂ ≈5.5×, to ≈1.5 grid steps for σ = 0.15 stick noise (probe:
        executed/raw std ≈ 0.45; β = 4 gave 0.8).
    likelihood_floor : float, default=1e-3
        Added to the clipped reward before the power: candidates no field covers keep a
        small likelihood instead of zero.
    prior_std : float, default=10.0
        Std (grid steps) of the Gaussian prior around the last executed action
        ("drift" of the intent between inputs).
    prior_uniform : float, default=0.05
        Uniform share ρ mixed into the prior, so a jump of intent is never impossible.
    belief_floor : float, default=0.002
        Share of uniform mass mixed into the posterior (every primitive stays drawable;
        ≈0.2 uniform draws per input at K = N, so outliers rarely undo the smoothing).
    bases : tuple of str, default=("time", "distance", "action")
        Bases to use where they apply (``time`` only on a v_x dimension, ``distance`` only
        with a reference path). ``action`` (the candidate's own action value) is our
        addition to Sect. 3.2.1. The hindsight bases ``smoothness`` and ``orthogonality``
        are implemented but off by default: measured with them the belief was wider and
        wandered, and LWPR hit ``max_rfs`` (their values move with the executed action, so
        the same candidate rarely maps to the same input twice); see docs/intent.md.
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
    held_input_steps : float or None, default=1.5
        A held stick (no new input event) farther than this many grid steps from the
        executed action, in any dimension, is treated as a repeated input at each tick:
        an operator holding the stick away from what executes is overriding the assistance
        (retention of control). None: held input never counts (strict ``a_{t+1} = a_t``).
    decision_period : float, default=0.1
        s between decisions assumed when the next candidates are evaluated (the input
        period at 10 Hz): candidates start from the reference state this much later.
    max_rfs : int, default=200
        Upper bound on receptive fields per LWPR model (DESIGN §10: a drifting input once
        created one field per sample).
    lwpr : dict
        LWPR parameters; default ``{}``: the library defaults of DESIGN §8. The paper's
        Table 3 (:func:`table3_lwpr`) is available but measured worse here: with
        ``w_gen = 0.3`` and ``w_prune = 0.5`` two neighbouring fields overlap above 0.5 at
        their midpoint, so fields are pruned and re-created every step (≈460 prunings in 30
        inputs) and the model forgets; with pruning off, ``penalty = 1.0`` widens the
        fields and the belief (executed/raw std ≈ 0.8 instead of 0.45).
    """

    mode: str = "selective"
    score_discount: float = 0.7
    switch_margin: float = 2.0
    queue_length: int = 10
    window: int = 5
    sigma_r: float = 3.0
    likelihood_power: float = 30.0
    likelihood_floor: float = 1e-3
    prior_std: float = 10.0
    prior_uniform: float = 0.05
    belief_floor: float = 0.002
    bases: tuple[str, ...] = ("time", "distance", "action")
    n_samples: int | None = None
    smoothness_scale: float = 0.2
    orthogonality_scale: float = 0.02
    time_scale: float = 5.0
    distance_scale: float = 0.05
    path_samples: int = 10
    feature_clip: float = 10.0
    held_input_steps: float | None = 1.5
    decision_period: float = 0.1
    max_rfs: int = 200
    lwpr: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        ints = {"queue_length": 1, "window": 1, "path_samples": 2, "max_rfs": 1}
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
        )
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.held_input_steps is not None and not self.held_input_steps > 0:
            raise ValueError(f"held_input_steps must be None or > 0, got {self.held_input_steps}")
        for name in ("prior_uniform", "belief_floor", "score_discount"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} must be in [0, 1], got {v!r}")
        known = ("smoothness", "orthogonality", "time", "distance", "action", "change")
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
