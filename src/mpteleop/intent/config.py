"""Configuration of the intent model and the adaptive policy: nested, self-describing.

:class:`IntentConfig` composes one frozen configuration per part of the model:

============  ========================  ===============================================
field         class                     part (module of :mod:`mpteleop.intent`)
============  ========================  ===============================================
``tracker``   :class:`TrackerConfig`    trend tracker (``tracker``)
``gate``      :class:`GateConfig`       reversion gate of the band (``gate``)
``preview``   :class:`PreviewConfig`    path-preview forecast (``preview``)
``free_space`` :class:`FreeSpaceConfig` free-space path hypothesis (``free_space``)
``belief``    :class:`BeliefConfig`     prior, likelihood, posterior (``belief``)
``features``  :class:`FeatureConfig`    reward bases and their scales (``features``)
``reward``    :class:`RewardConfig`     LWPR reward models, with ``lwpr`` (``reward``)
``sampling``  :class:`SamplingConfig`   the available set's draws and timing
============  ========================  ===============================================

Every leaf is declared once with :func:`mpteleop.settings.setting` (default, doc, unit,
range or choices); validation, ``--set`` parsing (``tracker.process_noise=0.1,1e-5``), the
ROS 2 parameters ``intent.<dotted name>`` and the table in docs/intent.md
(``python -m mpteleop.settings mpteleop.intent:IntentConfig docs/intent.md``) all come from
that declaration. Distances on the action grid are in *grid steps* of each dimension, so
one set of defaults serves every dimension whatever its unit.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from mpteleop.lwpr import PAPER_TABLE3
from mpteleop.settings import Settings, group, setting, update

MODES = ("selective", "rolling", "global")
PRIORS = ("tracked", "executed")
PRIOR_WIDTHS = ("scaled", "gain")
BAND_GATES = ("off", "reversion")
SAMPLINGS = ("systematic", "iid")
BASES = (
    "smoothness",
    "orthogonality",
    "time",
    "distance",
    "action",
    "change",
    "forecast",
    "clearance",
)
KERNELS = ("gaussian", "bisquare")
PRUNINGS = ("wider", "narrower")


@dataclass(frozen=True)
class TrackerConfig(Settings):
    """The trend tracker (:class:`~mpteleop.intent.tracker.TrendTracker`) of the raw input.

    Notes
    -----
    ``process_noise``: 0.1 follows the probe's sine intent (acceleration amplitude 0.55
    stick units/s²), 1e-5 averages a steady one; the better recent predictor forecasts.
    ``change_threshold`` = 4 gives 6e-5 false alarms per input for Gaussian noise.
    ``horizon``: longer horizons compensate part of the operator's response lag on a
    smoothly turning intent and cost at corners and jumps (probe, hand-model streams,
    docs/intent.md): a trade, not a default.
    """

    process_noise: tuple[float, ...] = setting(
        (0.1, 1e-5),
        doc="spectral densities of the trend filters' white-noise acceleration",
        unit="stick units²/s³",
        low=0.0,
    )
    change_threshold: float = setting(
        4.0,
        doc="distance from the forecast beyond which an input restarts the tracker",
        unit="predictive std",
        low=0.0,
        low_open=True,
    )
    noise_window: int = setting(
        40, doc="raw inputs in the noise estimate (second differences)", unit="inputs", low=4
    )
    noise_floor_steps: float = setting(
        0.5,
        doc="lower bound of the estimated stick noise's standard deviation",
        unit="grid steps",
        low=0.0,
        low_open=True,
    )
    discount: float = setting(
        0.9, doc="discount per input of the filters' predictive log scores", low=0.0, high=1.0
    )
    margin: float = setting(
        3.0,
        doc="by how much a filter with more process noise must beat the steadiest to forecast",
        unit="nats",
        low=0.0,
    )
    horizon: float | None = setting(
        None,
        doc="time ahead of the last input at which the intent is forecast for the belief",
        unit="s",
        low=0.0,
        low_open=True,
        none="the decision period (sampling.decision_period)",
    )


@dataclass(frozen=True)
class GateConfig(Settings):
    """The reversion gate (:class:`~mpteleop.intent.gate.ReversionGate`) of the band.

    Notes
    -----
    ``kind="reversion"`` (``tracked`` prior only, trend forecasts only: the path
    preview's forecast is judged by its own prequential fit) opens the band towards the
    raw stick when the stick's deviations from the forecast persist instead of reverting.
    For each reading the gate keeps the clip the band would have applied and fits, with
    discounting, the share of it the stick reverts by its reading ``horizon`` s later:
    β̂ ≈ 1 for white stick noise, ≤ 0 for a clean stick trailing a moving intent. The
    opening ``g = clip((β_hi − β̂)/(β_hi − β_lo), 0, 1)`` mixes into the belief, with
    weight g, a uniform share on the ⌈g²K⌉ candidates nearest the forecast (g = 1 offers
    the whole library: the raw stick passes). Probe (seeds 0–5, docs/intent.md):
    executed ÷ direct on the hand streams from 0.97–1.15 to 0.94–1.00.

    Pairs further apart than twice ``horizon`` are not scored: with readings sparser
    than that (the biped's every 0.26 s) the gate stays at its prior, open, unless
    ``sparse``, which pairs a reading with the next one once the typical reading interval
    (median of the last 5) exceeds 1.5 × the horizon. Measured at 0.26 s, the gate then
    partly closes on the simulated hands' steps (intent error up to 1.37 × direct), so
    ``sparse`` is off. ``reversion``: measured β̂ (5th–95th percentiles, probe):
    white-noise streams 0.31–1.21, the hands of A, B, C, N2 −0.46–0.32. Each scored clip
    is one vote (the reverted share, bounded to [−1, 2]) weighted by its size squared up
    to ``cap_steps``: a jump of intent is one large clip that must not outweigh the clips
    of the noise around it. ``prior_reversion`` None starts the gate open (β_lo).
    """

    kind: str = setting(
        "reversion",
        doc="reversion: open the band at a trend forecast towards the raw stick while the "
        "stick's deviations from it persist; off: never",
        choices=BAND_GATES,
    )
    horizon: float = setting(
        0.1,
        doc="time from a reading to the reading it is scored against (at most twice this)",
        unit="s",
        low=0.0,
        low_open=True,
    )
    sparse: bool = setting(False, doc="pair readings sparser than the horizon with the next one")
    discount: float = setting(
        0.95,
        doc="discount per scored pair of the gate's fit",
        low=0.0,
        high=1.0,
        low_open=True,
    )
    reversion: tuple[float, ...] = setting(
        (0.1, 0.3),
        doc="(β_lo, β_hi), β_lo < β_hi: fully open at a fitted reversion β̂ <= β_lo, "
        "closed at β̂ >= β_hi",
        length=2,
    )
    prior_weight: float = setting(
        4.0, doc="pseudo-evidence of the gate's prior β₀", unit="grid steps²", low=0.0
    )
    cap_steps: float = setting(
        3.0,
        doc="size up to which a scored clip's weight grows (as its square)",
        unit="grid steps",
        low=0.0,
        low_open=True,
    )
    prior_reversion: float | None = setting(
        None,
        doc="β₀, the gate's prior reversion (each vote lies in [-1, 2])",
        low=-1.0,
        high=2.0,
        none="β_lo, the gate starts open",
    )

    def _check(self) -> None:
        lo, hi = self.reversion
        if not lo < hi:
            raise ValueError(f"GateConfig.reversion must be (lo, hi) with lo < hi, got {lo, hi}")


@dataclass(frozen=True)
class PreviewConfig(Settings):
    """The path preview (:class:`~mpteleop.intent.preview.PreviewForecaster`).

    Notes
    -----
    Where the policy knows the path, the yaw-rate input is forecast from the path ahead (a
    least-squares fit, per operator and online, of the stick on the turn rates towards
    path points ahead and on the stick itself, at the delay that explains the stick best)
    instead of from the stick's own trend. ``lookaheads`` give 0.8–4 s of preview at
    0.5 m/s, the range of human steering preview; ``lags`` span the visual-motor delay
    0.14–0.25 s plus intermittent correction; ``forgetting`` 0.995 is a half-life of about
    14 s at 10 Hz.
    """

    enabled: bool = setting(
        True,
        doc="forecast the yaw rate from the reference path ahead where the path is known",
    )
    lookaheads: tuple[float, ...] = setting(
        (0.4, 0.8, 1.2, 1.6, 2.0),
        doc="look-ahead distances of the preview features",
        unit="m",
        low=0.0,
        low_open=True,
    )
    lags: tuple[float, ...] = setting(
        (0.1, 0.2, 0.3, 0.4, 0.5),
        doc="candidate delays of the stick behind the path",
        unit="s",
        low=0.0,
        low_open=True,
    )
    forgetting: float = setting(
        0.995,
        doc="forgetting factor per reading of the preview fits",
        low=0.0,
        high=1.0,
        low_open=True,
    )
    min_readings: int = setting(
        50,
        doc="readings before the preview forecasts (the trend tracker until then)",
        unit="readings",
        low=1,
    )


@dataclass(frozen=True)
class FreeSpaceConfig(Settings):
    """The free-space path hypothesis (:class:`~mpteleop.intent.free_space.FreeSpacePreview`).

    Notes
    -----
    Where no path is known but the policy has a map, the path preview's forecaster can be
    fed the turn rates towards the free-space centreline ahead (a greedy ascent of the
    clearance field from the robot's pose) instead of towards a known path; its
    look-ahead distances, lags and fits are the ``preview`` group's. The trace's step and
    turn limit give a curvature of at most 3.5 /m (a radius of 0.29 m); the cap says when
    space is open enough to go straight. A step towards more clearance gains at most
    ``step · sin(turn)``, so the trace climbs towards a centreline only while ``turn_cost``
    is below ``step`` per rad (at 0.1 m/rad, the cost of a 0.1 m step, it never left a wall
    it ran beside).
    """

    enabled: bool = setting(
        False,
        doc="forecast the yaw rate from the free-space centreline where a map but no path is known",
    )
    step: float = setting(
        0.1, doc="length of a step of the trace", unit="m", low=0.0, low_open=True
    )
    turn_limit: float = setting(
        0.35, doc="largest heading change per step of the trace", unit="rad", low=0.0, high=1.5
    )
    headings_per_side: int = setting(
        4,
        doc="headings tried per step on each side of straight on (2k + 1 in all)",
        low=0,
    )
    clearance_cap: float = setting(
        1.0,
        doc="clearance beyond which the trace goes straight",
        unit="m",
        low=0.0,
        low_open=True,
    )
    turn_cost: float = setting(
        0.02, doc="score lost per rad of turn of the trace", unit="m/rad", low=0.0
    )


@dataclass(frozen=True)
class BeliefConfig(Settings):
    """Prior, likelihood and posterior of the belief (Eq. 10; :mod:`~mpteleop.intent.belief`).

    Notes
    -----
    ``prior="tracked"``: a Gaussian around the trend tracker's forecast of the raw input
    one decision period ahead, with the forecast's own standard deviation (at least
    ``prior_min_steps``): the belief moves with the estimated rate of change of the intent
    instead of trailing it. ``executed``: a Gaussian of ``prior_std`` grid steps around
    the last executed action mixed with ``prior_uniform``.

    ``prior_scale``: with systematic draws every candidate whose belief exceeds 1/K is
    offered, so the offered band around a Gaussian of std s is about ±2.4 s at
    K = N = 101; a band narrower than the forecast's own uncertainty clips more noise than
    it adds forecast error. ``prior_width="gain"`` uses the spread of the tracker's own
    update of the intent by the next input, P / √(P + r), so the band narrows when the
    stick is noisy (measured, without the gate: hand streams 0.95–1.02 × direct instead
    of 0.97–1.11, white-noise sine 0.84–0.94 instead of 0.79–0.83).

    ``change_mass`` goes to the candidates farther than 2 × ``tracker.change_threshold``
    predictive standard deviations from the forecast, with density ∝ 1/distance: a jump
    of intent finds an available primitive near it at its first input.

    ``likelihood_power`` β = 1 lets R̂ reweight the forecast's belief without overruling
    it (β = 30 made a wide, noisy R̂ bump decide alone); the ``selective`` and ``paper``
    presets keep β = 30, where the prior at the executed action changes behaviour only
    when narrower than the stick noise. ``floor`` is 0 with the ``tracked`` prior: a stray
    uniform draw between the band and the change region caught inputs 30 grid steps from
    a steady intent (probe: executed/raw std up to 0.67 with 0.002).
    """

    prior: str = setting(
        "tracked",
        doc="prior of the belief: tracked (Gaussian at the trend forecast) or executed "
        "(around the last executed action)",
        choices=PRIORS,
    )
    prior_width: str = setting(
        "scaled",
        doc="tracked prior's std: scaled (prior_scale × the forecast's intent std) or gain "
        "(the spread of the tracker's update by the next input)",
        choices=PRIOR_WIDTHS,
    )
    prior_scale: float = setting(
        0.3,
        doc="tracked prior's std as a multiple of the forecast's intent std",
        low=0.0,
        low_open=True,
    )
    prior_min_steps: float = setting(
        0.5,
        doc="lower bound of the tracked prior's std",
        unit="grid steps",
        low=0.0,
        low_open=True,
    )
    change_mass: float = setting(
        0.12,
        doc="share of the belief for a change of intent, far from the forecast",
        low=0.0,
        high=1.0,
    )
    prior_std: float = setting(
        10.0,
        doc="std of the executed prior around the last executed action",
        unit="grid steps",
        low=0.0,
        low_open=True,
    )
    prior_uniform: float = setting(
        0.05, doc="uniform share mixed into the executed prior", low=0.0, high=1.0
    )
    likelihood_power: float = setting(
        1.0,
        doc="β in ℓ = (max(R̂, 0) + likelihood_floor)^β",
        low=0.0,
        low_open=True,
    )
    likelihood_floor: float = setting(
        1e-3,
        doc="added to the clipped predicted reward before the power",
        low=0.0,
        low_open=True,
    )
    floor: float = setting(0.0, doc="uniform share mixed into the posterior", low=0.0, high=1.0)


@dataclass(frozen=True)
class FeatureConfig(Settings):
    """Reward bases and their scaling (Sect. 3.2.1; :mod:`~mpteleop.intent.features`).

    Notes
    -----
    ``bases`` apply where they can (``time`` only on a v_x dimension, ``distance`` only
    with a reference path). ``forecast`` (the candidate's signed distance from the
    tracker's forecast, in predictive standard deviations) and ``action`` (the candidate's
    own action value) are additions to the paper; ``clearance`` is the paper's obstacle
    field (Sect. 3.2.1: the smallest clearance along the candidate, where the policy has a
    map). The hindsight bases ``smoothness`` and
    ``orthogonality`` are implemented but off by default: with them the belief was wider
    and wandered, and LWPR hit ``reward.max_rfs`` (docs/intent.md).
    """

    bases: tuple[str, ...] = setting(
        ("forecast", "time", "distance"),
        doc="bases of the reward features, where they apply",
        choices=BASES,
    )
    window: int = setting(
        5, doc="m, executed primitives in the history of the bases", unit="inputs", low=1
    )
    smoothness_scale: float = setting(
        0.2,
        doc="feature unit of the smoothness (and action, change) basis",
        unit="stick units",
        low=0.0,
        low_open=True,
    )
    orthogonality_scale: float = setting(
        0.02,
        doc="feature unit of the bounded orthogonality basis 1 − 1/ρ",
        low=0.0,
        low_open=True,
    )
    time_scale: float = setting(
        5.0,
        doc="feature unit of the time basis (guarded at v_min = 0.05 m/s)",
        unit="s/m",
        low=0.0,
        low_open=True,
    )
    distance_scale: float = setting(
        0.05,
        doc="feature unit of the distance basis (Eq. 14 area over the horizon)",
        unit="m²",
        low=0.0,
        low_open=True,
    )
    clearance_scale: float = setting(
        0.2,
        doc="feature unit of the clearance basis (smallest clearance along the candidate)",
        unit="m",
        low=0.0,
        low_open=True,
    )
    path_samples: int = setting(
        10, doc="S, samples of each candidate path for the distance and clearance bases", low=2
    )
    clip: float = setting(
        10.0,
        doc="scaled features are clipped to [0, clip] (bounded LWPR inputs)",
        low=0.0,
        low_open=True,
    )


@dataclass(frozen=True)
class LwprConfig(Settings):
    """Parameters of each LWPR reward model (:class:`~mpteleop.lwpr.LWPR`, scalar forms).

    Defaults: the reference library's. The paper's Table 3 (:func:`table3_lwpr`) is
    available but measured worse here: with ``w_gen = 0.3`` and ``w_prune = 0.5`` two
    neighbouring fields overlap above 0.5 at their midpoint, so fields are pruned and
    re-created every step (≈460 prunings in 30 inputs) and the model forgets; with pruning
    off, ``penalty = 1.0`` widens the fields and the belief (executed/raw std ≈ 0.8
    instead of 0.45).
    """

    init_D: float = setting(  # noqa: N815 (the reference library's name)
        25.0,
        doc="initial distance metric of new receptive fields (larger: narrower)",
        low=0.0,
        low_open=True,
    )
    init_alpha: float = setting(
        50.0, doc="initial learning rate of the metric's factor", low=0.0, low_open=True
    )
    w_gen: float = setting(
        0.1,
        doc="a field is created where the largest activation is <= w_gen",
        low=0.0,
        high=1.0,
        low_open=True,
        high_open=True,
    )
    w_prune: float = setting(
        1.0,
        doc="one of two fields both active above w_prune is pruned (1: never)",
        low=0.0,
        low_open=True,
    )
    penalty: float = setting(1e-6, doc="smoothness penalty γ on the distance metric", low=0.0)
    diag_only: bool = setting(True, doc="learn only a diagonal distance metric")
    update_D: bool = setting(True, doc="learn the distance metric")  # noqa: N815
    meta: bool = setting(False, doc="meta-learn the learning rates")
    meta_rate: float = setting(250.0, doc="meta learning rate", low=0.0, low_open=True)
    init_lambda: float = setting(
        0.999, doc="initial forgetting factor λ", low=0.0, high=1.0, low_open=True
    )
    tau_lambda: float = setting(
        0.9999, doc="τ of λ ← τλ + (1 − τ)λ_final per update", low=0.0, high=1.0
    )
    final_lambda: float = setting(
        0.99999, doc="final forgetting factor λ_final", low=0.0, high=1.0, low_open=True
    )
    init_S2: float = setting(  # noqa: N815
        1e-10, doc="initial PLS projection variances (regulariser)", low=0.0, low_open=True
    )
    add_threshold: float = setting(
        0.5,
        doc="a PLS projection is added below this ratio of the last two errors",
        low=0.0,
        low_open=True,
    )
    kernel: str = setting("gaussian", doc="receptive-field kernel", choices=KERNELS)
    norm_in: float = setting(1.0, doc="input normalisation", low=0.0, low_open=True)
    norm_out: float = setting(1.0, doc="output normalisation", low=0.0, low_open=True)
    cutoff: float = setting(
        0.001,
        doc="activation above which a trustworthy field predicts",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    prune: str = setting("wider", doc="which of two overlapping fields is pruned", choices=PRUNINGS)

    def kwargs(self) -> dict[str, object]:
        """Keyword arguments of :class:`~mpteleop.lwpr.LWPR` (without ``max_rfs``)."""
        return self.to_dict()


@dataclass(frozen=True)
class RewardConfig(Settings):
    """The LWPR reward models (Sect. 3.2.2; :class:`~mpteleop.intent.reward.RewardModel`).

    Notes
    -----
    ``mode``: ``rolling`` is the queue of ``queue_length`` models of the paper, the
    oldest predicts (time-varying intent); ``global`` one persistent model (single
    intent); ``selective`` global model + queue, the best recent predictor predicts
    (``score_discount`` 0.7 ≈ 3 inputs of memory; ``switch_margin`` guards against
    switching on noise). ``max_rfs`` bounds a drifting input, which once created one
    field per sample.
    """

    mode: str = setting(
        "global",
        doc="selective (global model + queue), rolling queue, or global",
        choices=MODES,
    )
    score_discount: float = setting(
        0.7,
        doc="discount of the predictive log score per input (selective mode)",
        low=0.0,
        high=1.0,
    )
    switch_margin: float = setting(
        2.0,
        doc="by how much a shorter-memory model must beat the longest to predict",
        unit="nats",
        low=0.0,
        low_open=True,
    )
    queue_length: int = setting(10, doc="l, LWPR models in the rolling queue", unit="inputs", low=1)
    sigma_r: float = setting(
        3.0,
        doc="width of the training reward exp(−(a − u)²/(2σ_r²)) around the raw input u",
        unit="grid steps",
        low=0.0,
        low_open=True,
    )
    max_rfs: int = setting(200, doc="upper bound on receptive fields per LWPR model", low=1)
    lwpr: LwprConfig = group(LwprConfig, doc="parameters of each LWPR model")


@dataclass(frozen=True)
class SamplingConfig(Settings):
    """The available set: how many candidates are drawn, how, and when (Algorithm 1).

    Notes
    -----
    ``method``: ``iid`` draws K with replacement (the paper); ``systematic`` takes one
    uniform offset and K evenly spaced quantiles of the belief (same expected counts,
    lower variance: a region of mass m always gets ⌊mK⌋ or ⌈mK⌉ draws).
    ``held_input_steps``: an operator holding the stick away from what executes is
    overriding the assistance (retention of control); 0.5 (the stick is on another grid
    value) because with 1.5 a perfectly held stick after a jump could stay 1–1.5 steps
    from what executes for good (probe, held-stick steps: 2 of 38 never within one step).
    """

    method: str = setting(
        "systematic", doc="draws of the available set: systematic or iid", choices=SAMPLINGS
    )
    n_samples: int | None = setting(
        None, doc="K, draws per dimension", low=1, none="K = N, the grid size"
    )
    refresh_on_hold: bool = setting(
        True,
        doc="between input events, feed held readings to the tracker and redraw the set",
    )
    held_input_steps: float | None = setting(
        0.5,
        doc="a held stick this far from the executed action counts as a repeated input",
        unit="grid steps",
        low=0.0,
        low_open=True,
        none="never (a_{t+1} = a_t between input events)",
    )
    decision_period: float = setting(
        0.1,
        doc="time between decisions assumed when the next candidates are evaluated",
        unit="s",
        low=0.0,
        low_open=True,
    )


@dataclass(frozen=True)
class IntentConfig(Settings):
    """Parameters of the intent model (per input dimension) and of Algorithm 1.

    Every leaf, with its type, default, range, unit and doc, is in the table of
    docs/intent.md (``mpteleop.settings.markdown_table(IntentConfig)``); the reasons for
    the defaults are in each group's notes.

    Examples
    --------
    >>> from mpteleop.settings import apply_overrides
    >>> cfg = apply_overrides(IntentConfig(), ["gate.kind=off", "tracker.horizon=0.2"])
    >>> cfg.gate.kind, cfg.horizon
    ('off', 0.2)
    """

    tracker: TrackerConfig = group(TrackerConfig, doc="the trend tracker")
    gate: GateConfig = group(GateConfig, doc="the reversion gate of the band")
    preview: PreviewConfig = group(PreviewConfig, doc="the path preview")
    free_space: FreeSpaceConfig = group(FreeSpaceConfig, doc="the free-space path hypothesis")
    belief: BeliefConfig = group(BeliefConfig, doc="prior, likelihood and posterior")
    features: FeatureConfig = group(FeatureConfig, doc="reward bases")
    reward: RewardConfig = group(RewardConfig, doc="LWPR reward models")
    sampling: SamplingConfig = group(SamplingConfig, doc="the available set")

    @property
    def horizon(self) -> float:
        """Forecast horizon of the belief, s (``tracker.horizon`` or the decision period)."""
        h = self.tracker.horizon
        return self.sampling.decision_period if h is None else h


def table3_lwpr(penalty: float = 1.0) -> LwprConfig:
    """LWPR parameters of the paper's Table 3 (others: the reference library defaults).

    ``init_D = 7``, ``init_alpha = 250``, ``w_gen = 0.3``, ``w_prune`` (w_cutoff) ``= 0.5``,
    ``meta = False``, ``penalty = 1.0``.
    """
    return LwprConfig.from_dict({**PAPER_TABLE3, "penalty": penalty})


#: LWPR parameters by the names of ``mpteleop probe --lwpr``: the library defaults, Table 3
#: (w_cutoff read as w_prune), without pruning, and without pruning at the library penalty.
LWPR_VARIANTS: Mapping[str, LwprConfig] = {
    "library": LwprConfig(),
    "table3": table3_lwpr(1.0),
    "table3-noprune": update(table3_lwpr(1.0), {"w_prune": 1.0}),
    "table3-noprune-lowpenalty": update(table3_lwpr(1.0), {"w_prune": 1.0, "penalty": 1e-6}),
}

#: The selective model: LWPR pool, action basis, prior at the executed action, i.i.d.
#: draws: steady intents are smoothed, a moving intent is trailed.
SELECTIVE = IntentConfig(
    gate=GateConfig(kind="off"),
    preview=PreviewConfig(enabled=False),
    belief=BeliefConfig(prior="executed", change_mass=0.0, likelihood_power=30.0, floor=0.002),
    features=FeatureConfig(bases=("time", "distance", "action")),
    reward=RewardConfig(mode="selective"),
    sampling=SamplingConfig(method="iid", refresh_on_hold=False, held_input_steps=1.5),
)

#: The paper's configuration: its bases (Sect. 3.2.1), Table 3 as printed, the rolling
#: queue of Sect. 3.2.2, i.i.d. draws (Algorithm 1). Not stated in the paper and kept from
#: the selective model: β, σ_r, the prior around the executed action, l = 10, m = 5.
PAPER = update(
    SELECTIVE,
    {
        "features.bases": ("smoothness", "orthogonality", "time", "distance"),
        "reward.mode": "rolling",
        "reward.lwpr": table3_lwpr(),
    },
)

#: Named configurations (``intent_preset``).
PRESETS: Mapping[str, IntentConfig] = {
    "anticipating": IntentConfig(),
    "selective": SELECTIVE,
    "paper": PAPER,
}
PRESET_NAMES = tuple(PRESETS)


def intent_preset(name: str, changes: Mapping[str, object] | None = None) -> IntentConfig:
    """A named intent configuration, optionally with dotted-name ``changes``.

    ``anticipating`` (the default :class:`IntentConfig`), ``selective`` or ``paper`` (its
    bases, Table 3 LWPR as printed, rolling queue); ``changes`` as for
    :func:`mpteleop.settings.update`, e.g. ``{"features.bases": ("distance",)}``.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones) or a bad change.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown intent preset {name!r}; valid: {', '.join(PRESET_NAMES)}")
    return update(PRESETS[name], changes or {})
