"""Intent inference: reward bases, LWPR reward regression, belief over primitives."""

from mpteleop.intent import bases
from mpteleop.intent.belief import draw, likelihood, moments, posterior, prior
from mpteleop.intent.config import IntentConfig, table3_lwpr
from mpteleop.intent.features import BASIS_NAMES, CandidateGeometry, active_bases, feature_matrix
from mpteleop.intent.model import DimensionIntent
from mpteleop.intent.reward import RewardModel, training_targets

__all__ = [
    "BASIS_NAMES",
    "CandidateGeometry",
    "DimensionIntent",
    "IntentConfig",
    "RewardModel",
    "active_bases",
    "bases",
    "draw",
    "feature_matrix",
    "likelihood",
    "moments",
    "posterior",
    "prior",
    "table3_lwpr",
    "training_targets",
]
