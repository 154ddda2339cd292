"""The study: protocol, runner and report.

- :mod:`~mpteleop.study.config`: :class:`StudyConfig` (validated; JSON/TOML files).
- :mod:`~mpteleop.study.trial`: :class:`TrialSpec`, :func:`run_trial` (one seeded trial),
  :func:`build_operator`.
- :mod:`~mpteleop.study.runner`: :func:`plan_trials` (randomised order), :func:`run_study`
  (parallel, resumable, failures recorded), :func:`replay_trial`.
- :mod:`~mpteleop.study.report`: :func:`write_report` (Markdown + PNG figures).
- The command ``mpteleop study`` is :mod:`mpteleop.cli.study`.
"""

from mpteleop.study.config import LOWPASS_RATES, StudyConfig, StudyConfigError
from mpteleop.study.runner import StudyRun, plan_trials, replay_trial, run_study
from mpteleop.study.trial import (
    TrialOutcome,
    TrialSpec,
    build_operator,
    run_trial,
    trial_seed,
)

__all__ = [
    "LOWPASS_RATES",
    "StudyConfig",
    "StudyConfigError",
    "StudyRun",
    "TrialOutcome",
    "TrialSpec",
    "build_operator",
    "plan_trials",
    "replay_trial",
    "run_study",
    "run_trial",
    "trial_seed",
]
