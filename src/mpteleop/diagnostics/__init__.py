"""Checks of the parts outside a study: scripted streams and operator plausibility.

* :mod:`~mpteleop.diagnostics.probe`: ``mpteleop probe``, scripted operator streams
  through the adaptive policy (intent error, belief concentration, timing).
* :mod:`~mpteleop.diagnostics.plausibility`: an operator flies a scenario on an ideal
  unicycle, without assistance (``ideal_unicycle_trial``).

The sub-modules are imported on use (``from mpteleop.diagnostics.probe import run_probe``).
"""
