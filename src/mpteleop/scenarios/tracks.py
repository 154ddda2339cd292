"""Track geometries of the paper's scenarios (Sect. 4.3–4.4), as :class:`Path` objects.

All tracks are sampled with vertex spacing ≤ ``ds`` and start (s = 0) at the point where the
matching scenario starts. Coordinates in metres, world frame, z up.

========================= ====== ======================================================
function                  closed geometry
========================= ====== ======================================================
:func:`racetrack`         yes    stadium 30 m × 10 m: two 20 m straights + two R = 5 m
                                 semicircles, counter-clockwise, centred at the origin,
                                 start mid bottom straight (0, −5) heading +x
:func:`lemniscate`        yes    lemniscate of Bernoulli 5 m end to end, start at the
                                 crossing (origin) heading +45°, right lobe first
:func:`circle`            yes    circle of radius 20 m centred at the origin, start
                                 (0, −20) heading +x (counter-clockwise)
:func:`sinusoid`          no     y = 1.5 sin(x), x ∈ [0, 4π], start at the origin
========================= ====== ======================================================
"""

from __future__ import annotations

import numpy as np

from mpteleop.scenarios.path import Path


def _check_pos(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value}")
    return value


def _arc(center: tuple[float, float], radius: float, a0: float, a1: float, ds: float) -> np.ndarray:
    """Points on a circular arc from angle a0 to a1 (both ends included), chord ≤ ds."""
    n = max(int(np.ceil(abs(a1 - a0) * radius / ds)), 1)
    a = np.linspace(a0, a1, n + 1)
    return np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])


def _line(p0: tuple[float, float], p1: tuple[float, float], ds: float) -> np.ndarray:
    n = max(int(np.ceil(np.hypot(p1[0] - p0[0], p1[1] - p0[1]) / ds)), 1)
    f = np.linspace(0.0, 1.0, n + 1)[:, None]
    return (1 - f) * np.asarray(p0) + f * np.asarray(p1)


def racetrack(
    length: float = 30.0, width: float = 10.0, height: float = 1.0, ds: float = 0.05
) -> Path:
    """Stadium-shaped closed track (the quadrotor racetrack, 30 m × 10 m at 1 m height).

    Two straights of ``length − width`` joined by semicircles of radius ``width / 2``, so the
    outer extent is ``length × width`` and the track length is
    ``2 (length − width) + π width`` (= 40 + 10π ≈ 71.42 m by default; the polyline chords
    make it shorter by < 1e-5 relative at ds = 0.05).

    Parameters
    ----------
    length, width : float
        Outer extent along x and y, m; ``length ≥ width > 0`` (equal gives a circle).
    height : float
        Constant z, m.
    ds : float
        Maximum vertex spacing, m.
    """
    length, width = _check_pos("length", length), _check_pos("width", width)
    ds = _check_pos("ds", ds)
    if length < width:
        raise ValueError(f"length ({length}) must be >= width ({width})")
    r = 0.5 * width
    h = 0.5 * (length - width)  # half straight
    pieces = []
    if h > 0:
        pieces.append(_line((0.0, -r), (h, -r), ds))
    pieces.append(_arc((h, 0.0), r, -0.5 * np.pi, 0.5 * np.pi, ds))
    if h > 0:
        pieces.append(_line((h, r), (-h, r), ds))
    pieces.append(_arc((-h, 0.0), r, 0.5 * np.pi, 1.5 * np.pi, ds))
    if h > 0:
        pieces.append(_line((-h, -r), (0.0, -r), ds))
    xy = np.vstack([pc[:-1] for pc in pieces])  # drop each piece's end (= next start)
    return Path(np.column_stack([xy, np.full(len(xy), float(height))]), closed=True)


def lemniscate(length: float = 5.0, height: float = 1.0, ds: float = 0.02) -> Path:
    """Figure-eight: the lemniscate of Bernoulli, ``length`` m end to end, closed.

    With half-width ``a = length / 2``:
    ``x = a cos t / (1 + sin² t)``, ``y = a sin t cos t / (1 + sin² t)``.
    Lateral extent ±a/(2√2) (±0.88 m at 5 m), curve length ≈ 5.2441 a (≈ 13.11 m),
    curvature 3 r / a² at distance r from the centre: zero at the crossing, largest at the
    tips (1.2 m⁻¹ at 5 m, i.e. ω = 0.6 rad/s at 0.5 m/s). Bernoulli rather than Gerono
    (``x = a sin t, y = a sin t cos t``) because it is the curve the name denotes and its
    straight-ish crossing and tight tips make the free-form task a clear two-lobe manoeuvre.

    The path starts at the crossing heading +45° (into the right lobe, clockwise), comes
    back through the crossing at s = length/2 heading +135° into the left lobe
    (counter-clockwise). It crosses itself, so project with a hint near the crossing
    (see :meth:`Path.project`, :meth:`Path.track`).
    """
    length, ds = _check_pos("length", length), _check_pos("ds", ds)
    a = 0.5 * length
    tau = np.linspace(0.0, 2.0 * np.pi, 20001)[:-1]
    t = 0.5 * np.pi - tau
    den = 1.0 + np.sin(t) ** 2
    x = a * np.cos(t) / den
    y = a * np.sin(t) * np.cos(t) / den
    dense = Path(np.column_stack([x, y, np.full_like(x, float(height))]), closed=True)
    return dense.resample(ds)


def circle(radius: float = 20.0, height: float = 0.0, ds: float = 0.1) -> Path:
    """Circle of ``radius`` m (humanoid circular track), counter-clockwise from (0, −r)."""
    radius, ds = _check_pos("radius", radius), _check_pos("ds", ds)
    xy = _arc((0.0, 0.0), radius, -0.5 * np.pi, 1.5 * np.pi, ds)[:-1]
    return Path(np.column_stack([xy, np.full(len(xy), float(height))]), closed=True)


def sinusoid(
    amplitude: float = 1.5,
    wavenumber: float = 1.0,
    x_end: float = 4.0 * np.pi,
    height: float = 0.0,
    ds: float = 0.02,
) -> Path:
    """Open sinusoid ``y = amplitude · sin(wavenumber · x)``, x ∈ [0, x_end] (humanoid track).

    The paper's "frequency 1 m⁻¹, amplitude 1.5 m" is read as y = 1.5 sin(x):
    curvature up to amplitude·wavenumber² = 1.5 m⁻¹ (one cycle per metre would reach
    ≈59 m⁻¹, which no walker follows).
    """
    amplitude = float(amplitude)
    wavenumber, x_end = _check_pos("wavenumber", wavenumber), _check_pos("x_end", x_end)
    ds = _check_pos("ds", ds)
    x = np.linspace(0.0, x_end, max(int(np.ceil(x_end / (0.1 * ds))), 2) + 1)
    y = amplitude * np.sin(wavenumber * x)
    dense = Path(np.column_stack([x, y, np.full_like(x, float(height))]), closed=False)
    return dense.resample(ds)


#: Track factories by name (defaults = the paper's dimensions).
PATHS = {"racetrack": racetrack, "lemniscate": lemniscate, "circle": circle, "sinusoid": sinusoid}


def get_path(name: str, **kwargs) -> Path:
    """Build the named track with its default dimensions (or ``kwargs`` overrides).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones).
    """
    try:
        factory = PATHS[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(PATHS))
        raise ValueError(f"unknown path {name!r}; valid names: {valid}") from None
    return factory(**kwargs)
