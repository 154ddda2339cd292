"""Figures of a study (the paper's Fig. 8–11, 13 and 17), drawn from trial outcomes.

Every function takes the :class:`~mpteleop.study.trial.TrialOutcome` objects of one
scenario (any order), draws with matplotlib's Agg backend and writes one PNG, returning
its path. Nothing here computes a metric that the report does not also print.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mpteleop.conditions import CONDITIONS, condition_names
from mpteleop.metrics import input_frequency

__all__ = [
    "CONDITION_COLORS",
    "CONDITION_LABELS",
    "draw_entropy",
    "draw_input_frequency",
    "draw_odometry",
    "draw_prediction",
    "draw_subsample",
    "frequency_curve",
]

#: Figure colour and label of each registered condition.
CONDITION_COLORS = {c.name: c.color or None for c in CONDITIONS}
CONDITION_LABELS = {c.name: c.label or c.name for c in CONDITIONS}
#: Sliding window of the input-frequency curves, s (1 s steps).
FREQ_WINDOW = 5.0


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _ordered(values: Sequence[str], preferred: Sequence[str]) -> list[str]:
    seen = list(dict.fromkeys(values))
    return [v for v in preferred if v in seen] + [v for v in seen if v not in preferred]


def _axes_of(outcomes):
    conds = _ordered([o.spec.condition for o in outcomes], condition_names())
    ops = _ordered([o.spec.operator for o in outcomes], ())
    return conds, ops


def _save(fig, out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    _pyplot().close(fig)
    return out


def draw_odometry(outcomes, path, out: Path, title: str = "") -> Path:
    """Trajectories (x–y) per operator (rows) × condition (columns), path dashed (Fig. 8, 11)."""
    plt = _pyplot()
    conds, ops = _axes_of(outcomes)
    v = np.asarray(path.vertices)
    span = np.ptp(v[:, :2], axis=0) + 1e-9
    aspect = span[0] / span[1]
    w = 4.2
    h = max(1.6, min(4.2, w / aspect)) + 0.5
    fig, axes = plt.subplots(
        len(ops),
        len(conds),
        figsize=(w * len(conds), h * len(ops)),
        squeeze=False,
        sharex=True,
        sharey=True,
    )
    for i, op in enumerate(ops):
        for j, c in enumerate(conds):
            ax = axes[i][j]
            ax.plot(v[:, 0], v[:, 1], "k--", lw=0.8, alpha=0.6)
            for o in sorted(
                (o for o in outcomes if o.spec.operator == op and o.spec.condition == c),
                key=lambda o: o.spec.trial,
            ):
                p = o.result.position
                ax.plot(p[:, 0], p[:, 1], lw=0.9, alpha=0.85, label=f"trial {o.spec.trial}")
            ax.set_aspect("equal", adjustable="box")
            if i == 0:
                ax.set_title(CONDITION_LABELS.get(c, c))
            if j == 0:
                ax.set_ylabel(f"operator {op}\ny [m]")
            if i == len(ops) - 1:
                ax.set_xlabel("x [m]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, out)


def draw_entropy(rows: Sequence[dict], out: Path, title: str = "") -> Path:
    """Steering entropy per operator and condition: mean ± std bars and trial dots (Fig. 9a, 10a).

    ``rows`` are ``trials.csv`` rows of one scenario (with ``steering_entropy``).
    """
    plt = _pyplot()
    rows = [r for r in rows if r.get("status") != "error"]
    conds = _ordered([r["condition"] for r in rows], condition_names())
    ops = _ordered([r["operator"] for r in rows], ()) + ["all"]
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(ops), 3.6))
    width = 0.8 / max(len(conds), 1)
    for j, c in enumerate(conds):
        for i, op in enumerate(ops):
            vals = np.array(
                [
                    r["steering_entropy"]
                    for r in rows
                    if r["condition"] == c and (op == "all" or r["operator"] == op)
                ],
                dtype=float,
            )
            vals = vals[np.isfinite(vals)]
            if not vals.size:
                continue
            x = i + (j - (len(conds) - 1) / 2) * width
            std = float(np.std(vals, ddof=1)) if vals.size > 1 else 0.0
            ax.bar(
                x,
                vals.mean(),
                width * 0.9,
                yerr=std,
                capsize=3,
                color=CONDITION_COLORS.get(c, None),
                alpha=0.75,
                label=CONDITION_LABELS.get(c, c) if i == 0 else None,
            )
            ax.plot(np.full(vals.size, x), vals, "k.", ms=3)
    ax.set_xticks(range(len(ops)), [f"operator {o}" if o != "all" else "all" for o in ops])
    ax.set_ylabel("steering entropy H [-]")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="lower right")
    else:
        ax.text(0.5, 0.5, "no steering entropy (α undefined)", ha="center", transform=ax.transAxes)
    ax.set_title(title or "Steering entropy (mean ± std over trials, dots: trials)")
    fig.tight_layout()
    return _save(fig, out)


def frequency_curve(
    outcomes, window: float = FREQ_WINDOW
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Input events per second in sliding ``window`` s windows (1 s steps), over trials.

    Returns
    -------
    centre : ndarray (W,)
        Window centres, s.
    mean, std : ndarray (W,)
        Mean and std (ddof=0) over the trials whose duration covers the window.
    n : ndarray (W,)
        Number of trials covering each window.
    """
    curves = []
    for o in outcomes:
        f = input_frequency(
            o.result.event_times,
            max(o.result.duration, 1e-9),
            window=window,
            step=1.0,
            t0=float(o.result.time[0]),
        )
        curves.append(f.rate)
    if not curves:
        return (np.zeros(0),) * 4
    w = max(len(c) for c in curves)
    m = np.full((len(curves), w), np.nan)
    for i, c in enumerate(curves):
        m[i, : len(c)] = c
    n = np.sum(np.isfinite(m), axis=0)
    with np.errstate(invalid="ignore"):
        mean = np.nanmean(m, axis=0)
        std = np.nanstd(m, axis=0)
    centre = np.arange(w) * 1.0 + window / 2
    return centre, mean, std, n


def draw_input_frequency(outcomes, out: Path, title: str = "") -> Path:
    """Input frequency over time per operator, mean ± std over trials (Fig. 9b, 10b)."""
    plt = _pyplot()
    conds, ops = _axes_of(outcomes)
    fig, axes = plt.subplots(1, len(ops), figsize=(4.4 * len(ops), 3.2), squeeze=False, sharey=True)
    for i, op in enumerate(ops):
        ax = axes[0][i]
        for c in conds:
            group = [o for o in outcomes if o.spec.operator == op and o.spec.condition == c]
            x, mean, std, _ = frequency_curve(group)
            if not x.size:
                continue
            col = CONDITION_COLORS.get(c)
            ax.plot(x, mean, color=col, label=CONDITION_LABELS.get(c, c))
            ax.fill_between(x, mean - std, mean + std, color=col, alpha=0.2, lw=0)
        ax.set_title(f"operator {op}")
        ax.set_xlabel("time [s]")
        if i == 0:
            ax.set_ylabel(f"inputs per second ({FREQ_WINDOW:g} s window)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, out)


def _examples(outcomes, n: int = 3):
    """Up to ``n`` adaptive trials, one per operator first (lowest trial number)."""
    adaptive = sorted(
        (o for o in outcomes if o.spec.condition == "adaptive"),
        key=lambda o: (o.spec.trial, o.spec.operator),
    )
    picked, ops = [], set()
    for o in adaptive:
        if o.spec.operator not in ops:
            picked.append(o)
            ops.add(o.spec.operator)
    for o in adaptive:
        if len(picked) >= n:
            break
        if o not in picked:
            picked.append(o)
    return picked[:n]


def draw_prediction(outcomes, path, out: Path, title: str = "") -> Path | None:
    """Fig. 13: odometry and input prediction of up to three adaptive trials.

    Odometry (left) and raw input vs predicted mean ± 2 std (right). None if there is no
    adaptive trial.
    """
    plt = _pyplot()
    ex = _examples(outcomes)
    if not ex:
        return None
    v = np.asarray(path.vertices)
    fig, axes = plt.subplots(
        len(ex), 2, figsize=(11, 2.8 * len(ex)), squeeze=False, gridspec_kw={"width_ratios": [1, 2]}
    )
    for i, o in enumerate(ex):
        ax = axes[i][0]
        ax.plot(v[:, 0], v[:, 1], "k--", lw=0.8, alpha=0.6)
        ax.plot(o.result.position[:, 0], o.result.position[:, 1], color="tab:blue", lw=0.9)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"operator {o.spec.operator}, trial {o.spec.trial}", fontsize=9)
        ax = axes[i][1]
        t = o.result.event_times
        u = o.result.signals["input_stick"]
        mu = o.result.signals["belief_mean"]
        sd = o.result.signals["belief_std"]
        ax.fill_between(
            t,
            mu - 2 * sd,
            mu + 2 * sd,
            color="tab:blue",
            alpha=0.2,
            lw=0,
            label="predicted mean ± 2 std",
        )
        ax.plot(t, mu, color="tab:blue", lw=1.0, label="predicted mean")
        ax.plot(t, u, color="tab:red", lw=0.9, label="raw input")
        ax.set_ylabel("ω stick [-]")
        if i == len(ex) - 1:
            ax.set_xlabel("time [s]")
        if i == 0:
            ax.legend(fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, out)


def draw_subsample(outcomes, library_size: int, out: Path, title: str = "") -> Path | None:
    """Fig. 17a, b: size of the available set offered at each input over time.

    Shown for up to three adaptive trials. None if there is no adaptive trial.
    """
    plt = _pyplot()
    ex = _examples(outcomes)
    if not ex:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for o in ex:
        ax.plot(
            o.result.event_times,
            o.result.subsample_size,
            lw=0.9,
            label=f"operator {o.spec.operator}, trial {o.spec.trial}",
        )
    ax.axhline(library_size, color="k", ls=":", lw=0.8, label=f"library N = {library_size}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("primitives offered per input")
    ax.set_ylim(0, library_size * 1.08)
    ax.legend(fontsize=8)
    ax.set_title(title or "Subsampled set size at each input")
    fig.tight_layout()
    return _save(fig, out)
