"""Feature matrix for the reward regression: the bases, scaled to fixed units and clipped.

Fixed scales (not statistics of the data) keep the LWPR inputs stationary and bounded
(normalising by the first step's statistics instead made the inputs drift, and LWPR grew
a receptive field per sample).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpteleop.intent import bases
from mpteleop.intent.config import BASES, FeatureConfig

#: Every basis by name, in the order of the feature columns.
BASIS_NAMES = BASES

#: The forecast basis is the signed z-score plus this offset, clipped to [0, feature_clip].
FORECAST_OFFSET = 5.0


@dataclass(frozen=True)
class CandidateGeometry:
    """What the bases need about the N candidates of one input dimension.

    Attributes
    ----------
    actions : ndarray (N,)
        Candidate values of this dimension, stick units.
    end_points : ndarray (N, 3) or None
        Candidate positions at T, m (orthogonality basis only).
    v_x : ndarray (N,)
        Candidate forward speeds, m/s.
    paths : ndarray (N, S, 3) or None
        Sampled candidate paths over [0, T] (distance basis only).
    reference : ndarray (S, 3) or None
        Matching stretch of the reference path (distance basis only).
    forecast : tuple of float or None
        (mean, predictive std) of the raw input at the next decision, stick units
        (forecast basis only).
    clearance : ndarray (N,) or None
        Smallest clearance along each candidate's samples, m (clearance basis only).
    """

    actions: np.ndarray
    end_points: np.ndarray | None
    v_x: np.ndarray
    paths: np.ndarray | None = None
    reference: np.ndarray | None = None
    forecast: tuple[float, float] | None = None
    clearance: np.ndarray | None = None


def active_bases(
    wanted: tuple[str, ...], varies_v_x: bool, has_reference: bool, has_map: bool = False
) -> tuple[str, ...]:
    """The ``wanted`` bases that can differ between the candidates of a dimension.

    ``time`` is constant unless the dimension is v_x; ``distance`` needs a reference path,
    ``clearance`` a map. Constant bases carry no information about which candidate the
    operator prefers.
    """
    out = []
    for name in BASIS_NAMES:
        if name not in wanted:
            continue
        if name == "time" and not varies_v_x:
            continue
        if name == "distance" and not has_reference:
            continue
        if name == "clearance" and not has_map:
            continue
        out.append(name)
    if not out:
        raise ValueError(f"none of the bases {wanted} applies to this dimension")
    return tuple(out)


def feature_matrix(
    names: tuple[str, ...],
    config: FeatureConfig,
    history_actions: np.ndarray,
    history_points: np.ndarray,
    geometry: CandidateGeometry,
) -> np.ndarray:
    """Scaled, clipped features (N, len(names)).

    Parameters
    ----------
    history_actions : ndarray (h,)
        Executed actions of this dimension, oldest first (h ≥ 1), stick units.
    history_points : ndarray (h, 3)
        End points of those executed primitives, m.

    Notes
    -----
    Smoothness uses only its candidate-dependent term ``|a_{t+1} − a_t|``: the past sum of
    Eq. (11) is the same for every candidate and would only shift the LWPR inputs over
    time. Orthogonality uses the bounded form ``1 − 1/ρ`` of the corrected Eq. (12).

    The ``action`` basis is the candidate's own action value in this dimension (shifted to
    [0, 2] stick units, same scale as smoothness): like the time basis ``1/v_x`` of Eq. (13)
    it is a property of the primitive itself, and it lets the reward say *which* turn rate
    the operator wants. Without it every hindsight basis is symmetric about the current
    action (straight flight), and the regression can only learn "stay near the current
    action" (measured in ``mpteleop probe``; see docs/intent.md).
    """
    cols = []
    last = float(history_actions[-1])
    for name in names:
        if name == "smoothness":
            col = bases.smoothness(np.array([last]), geometry.actions) / config.smoothness_scale
        elif name == "orthogonality":
            if geometry.end_points is None:
                raise ValueError("the orthogonality basis needs the candidates' end points")
            raw = bases.orthogonality(history_points[0], history_points[-1], geometry.end_points)
            col = bases.bounded(raw) / config.orthogonality_scale
        elif name == "change":
            col = (np.asarray(geometry.actions, dtype=float) - last + 2.0) / config.smoothness_scale
        elif name == "forecast":
            if geometry.forecast is None:
                raise ValueError("the forecast basis needs the tracker's forecast")
            mean, std = geometry.forecast
            z = (np.asarray(geometry.actions, dtype=float) - mean) / max(std, 1e-12)
            col = z + FORECAST_OFFSET
        elif name == "action":
            col = (np.asarray(geometry.actions, dtype=float) + 1.0) / config.smoothness_scale
        elif name == "time":
            col = bases.time_cost(geometry.v_x) / config.time_scale
        elif name == "clearance":
            if geometry.clearance is None:
                raise ValueError("the clearance basis needs the candidates' clearances")
            col = np.asarray(geometry.clearance, dtype=float) / config.clearance_scale
        elif name == "distance":
            if geometry.paths is None or geometry.reference is None:
                raise ValueError("the distance basis needs candidate paths and a reference")
            col = bases.distance_error(geometry.paths, geometry.reference) / config.distance_scale
        else:
            raise ValueError(f"unknown basis {name!r}; choose from {BASIS_NAMES}")
        cols.append(col)
    x = np.stack(cols, axis=1)
    return np.clip(np.nan_to_num(x, nan=config.clip), 0.0, config.clip)
