"""The walking humanoid's tools: the commands of ``mpteleop humanoid`` and their checks.

- :mod:`~mpteleop.humanoid.commands`: build and inspect the gait library, optimise the
  gait, draw the walker (one function per ``mpteleop humanoid`` action).
- :mod:`~mpteleop.humanoid.verify`: :func:`compare_models`, the step map against the full
  hybrid simulation on a circle.
"""
