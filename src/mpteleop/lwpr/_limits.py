"""The magnitude bounds of a model's state, by kind of value (what ``load`` accepts).

Training values are limited to ``|x / norm_in|, |y / norm_out| <= A`` with ``A = MAX_ABS``
(1e50), and the state is kept in those normalised units. Every float of a receptive field
belongs to one of these kinds:

============  =====================================  =====================================
kind          values                                 bound, and why training stays inside
============  =====================================  =====================================
positions     centres, weighted input means, beta0   ``|v| <= A``: a centre is a training
                                                     input, the others are weighted means
                                                     of training values (``POSITION_MAX``
                                                     adds 1e-6 relative for rounding)
directions    the PLS directions U                   ``|v| <= 1``: unit vectors
counts        n_data, sum_w (and the sample count    ``[0, 2**53]``: adding 1 (or a weight
              of ``stats``)                          <= 1) to a float64 of 2**53 rounds
                                                     back to it, so a count stops there
sums          weighted input variances, SSs2,        ``|v| <= 1e120``: at most 2**53 terms
              SSYres, SXresYres, SSXres, sum_e2,     (a count), each a weight <= 1 times
              sum_e_cv2, SSp; and their ratios P     two residuals of at most 2A: 2**53 ·
              (SSXres / SSs2) and beta (SSYres /     (2e50)² = 3.6e116 < 1e120 (ratios:
              SSs2)                                  regression coefficients, far smaller
                                                     in every trained model seen)
guarded       M, D, alpha, b, h (metric and meta     finite only: every update of these is
              learning), H, r (traces), s (scratch)  checked (a step that would make them
                                                     non-finite is discarded), s is written
                                                     before it is read
============  =====================================  =====================================

Why these bounds keep an update finite: the update multiplies a position by a count (at
most 1e66), squares a position or a sum (``|SXresYres|²`` is at most 1e240 · d), multiplies a
sum or a ratio by a residual of data of the model's scale (at most about 1e240), and divides
only by values it has just made positive (``SSs2 >= MIN_S2``, ``sum_w >= w``): every
intermediate stays below the float64 maximum (1.8e308). Values beyond the bounds (1e155 and
up) made the next update on good data overflow to inf/NaN. Tested: random single values of
a saved model set anywhere up to ±1e308 are refused or leave the next update finite, and
models trained on values near the ±1e50 limit load. (The bounds cannot promise more for
data far beyond the model's scale: a ratio at its bound times a residual of 1e50 is 1e170,
and its square overflows.) ``stats`` is in raw input units: its means are positions times
``norm_in``, its variances sums times ``norm_in²``.
"""

from __future__ import annotations

from . import _kernels as K

#: Largest magnitude of a position (centre, weighted mean, beta0), normalised units.
POSITION_MAX = K.MAX_ABS * (1.0 + 1e-6)
#: Largest magnitude of a PLS direction entry (unit vectors; 1e-6 for rounding).
DIRECTION_MAX = 1.0 + 1e-6
#: Largest count (n_data, sum_w, the sample count of ``stats``).
COUNT_MAX = 2.0**53
#: Largest magnitude of a sum (variances, SSs2, SSYres, SXresYres, SSXres, error sums, SSp)
#: and of the ratios P and beta.
SUM_MAX = 1e120

#: (array, row, what, low, high) of every bounded row of a field's arrays; ``low`` None
#: means ``|v| <= high``. The guarded rows (M, D, alpha, b, h, H, r, s) are only finite.
FIELD_BOUNDS: tuple[tuple[str, int, str, float | None, float], ...] = (
    ("xvec", K.X_C, "centres", None, POSITION_MAX),
    ("xvec", K.X_MEAN, "input means", None, POSITION_MAX),
    ("scal", K.S_BETA0, "beta0", None, POSITION_MAX),
    ("proj", K.P_U, "projection directions U", None, DIRECTION_MAX),
    ("pvec", K.V_SUMW, "weight sums", 0.0, COUNT_MAX),
    ("pvec", K.V_NDATA, "sample counts", 0.0, COUNT_MAX),
    ("xvec", K.X_VAR, "input variances", 0.0, SUM_MAX),
    ("pvec", K.V_SSS2, "projection variances", 0.0, SUM_MAX),
    ("pvec", K.V_SSY, "SSYres", None, SUM_MAX),
    ("proj", K.P_SXY, "SXresYres", None, SUM_MAX),
    ("proj", K.P_SXR, "SSXres", None, SUM_MAX),
    ("scal", K.S_SUME2, "error sums", 0.0, SUM_MAX),
    ("pvec", K.V_SECV, "cross-validation errors", 0.0, SUM_MAX),
    ("scal", K.S_SSP, "SSp", 0.0, SUM_MAX),
    ("proj", K.P_P, "projection loadings P", None, SUM_MAX),
    ("pvec", K.V_BETA, "regression coefficients beta", None, SUM_MAX),
)
