"""Sweeps: one study per point of a grid or a seeded random design over study settings.

- :mod:`~mpteleop.study.sweep.spec`: :class:`SweepSpec` (validated; TOML/JSON files), the
  design's points.
- :mod:`~mpteleop.study.sweep.run`: :func:`run_sweep` (each point's study on one
  executor, resumable), the combined table.
- :mod:`~mpteleop.study.sweep.paired`: the paired ``treatment − reference`` difference
  with its interval.
- :mod:`~mpteleop.study.sweep.report`: ``sweep.md``; the figures are
  :mod:`mpteleop.figures.sweep`.
- The command ``mpteleop sweep`` is :mod:`mpteleop.cli.sweep`.
"""

from mpteleop.study.sweep.run import SweepRun, run_sweep
from mpteleop.study.sweep.spec import Parameter, Point, SweepSpec, SweepSpecError

__all__ = ["Parameter", "Point", "SweepRun", "SweepSpec", "SweepSpecError", "run_sweep"]
