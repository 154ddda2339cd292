"""``mpteleop probe``: the adaptive policy on scripted operator streams."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from mpteleop.cli.options import add_command, add_json, add_seed, add_set, choice
from mpteleop.intent.config import LWPR_VARIANTS
from mpteleop.validators import UsageError, finite_float, names, nonnegative_float

PRESETS = ("anticipating", "selective", "paper")
LWPR_SETS = tuple(LWPR_VARIANTS)


def add_parser(sub) -> None:
    """Register ``probe`` on ``sub``."""
    p = add_command(
        sub,
        "probe",
        run,
        help="diagnose the adaptive policy on scripted operator streams",
        description="Drive the adaptive policy with a constant noisy intent, intent steps "
        "across the range, a sine and a linear ramp, a forced uniform belief, and the "
        "simulated operators' hand and device driven by scripted intents (hand streams); "
        "print belief concentration, subsample size, executed vs raw std, retention time, "
        "intent errors against direct, agreement with direct and per-step timing.",
    )
    add_json(p)
    add_seed(p, 0, "seed of the scripted streams and policy (>= 0)")
    p.add_argument(
        "--noise",
        type=nonnegative_float,
        default=0.15,
        help="stick noise σ of the constant stream, stick units (>= 0)",
    )
    p.add_argument(
        "--omega",
        type=finite_float,
        default=0.9,
        help="constant intent ω*, rad/s (beyond the library's range the stick saturates)",
    )
    p.add_argument(
        "--input-interval",
        type=finite_float,
        default=0.1,
        help="s between two readings of the scripted and hand streams, in (0, 1] (e.g. 0.26: "
        "the walking humanoid's); the intents keep their time scales in s",
    )
    add_set(p)
    p.add_argument(
        "--preset",
        type=choice("preset", PRESETS),
        choices=PRESETS,
        default="anticipating",
        help="named intent configuration: anticipating (the default: trend tracker, belief "
        "at the forecast), selective (the previous default) or paper (its bases, Table 3 "
        "as printed, rolling queue)",
    )
    p.add_argument(
        "--lwpr",
        type=choice("LWPR parameter set", LWPR_SETS),
        choices=LWPR_SETS,
        default=None,
        help="LWPR parameters (default: the preset's): library defaults, the "
        "paper's Table 3 with w_cutoff read as w_prune, without pruning, or "
        "without pruning and with the library penalty 1e-6",
    )
    p.add_argument(
        "--bases",
        type=names,
        default=None,
        help="comma-separated bases, e.g. smoothness,orthogonality (the paper's "
        "hindsight bases) or action (default: the preset's, where they apply)",
    )
    p.add_argument(
        "--map",
        type=names,
        default=None,
        metavar="SCENARIOS",
        help="also run the map streams on these obstacle scenarios (comma-separated, e.g. "
        "forest,warehouse): the open-loop intent error of the free-space forecast and of "
        "the operator's own plan (a ceiling) against the raw stick",
    )
    p.add_argument(
        "--walk",
        type=names,
        default=None,
        metavar="SCENARIOS",
        help="also run the walk streams on these humanoid scenarios (circle,sinusoid; the "
        "humanoid extra): the open-loop intent error of the path preview on the heading "
        "axis, read twice per step, against the raw stick",
    )
    p.add_argument(
        "--record",
        default=None,
        help="also save the constant-stream run to this .npz (for `mpteleop plot`)",
    )


def record_path(text: str) -> str:
    """``--record``: a file name ending in ``.npz`` (not a folder)."""
    if not text.endswith(".npz") or Path(text).is_dir():
        raise UsageError(f"--record {text!r}: expected a file name ending in .npz")
    return text


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float as None, so that it is valid JSON."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def run(args: argparse.Namespace) -> int:
    """Run the probe; print its table (or JSON)."""
    import json

    from mpteleop.diagnostics.probe import ProbeConfig, format_probe, run_probe
    from mpteleop.intent.config import intent_preset
    from mpteleop.settings import apply_overrides

    changes: dict[str, Any] = {}
    if args.lwpr is not None:
        changes["reward.lwpr"] = LWPR_VARIANTS[args.lwpr]
    if args.bases:
        changes["features.bases"] = tuple(args.bases)
    try:
        intent = apply_overrides(intent_preset(args.preset, changes), args.set or [])
        cfg = ProbeConfig(
            seed=args.seed,
            noise=args.noise,
            omega=args.omega,
            input_interval=args.input_interval,
            map_scenarios=tuple(args.map or ()),
            walk_scenarios=tuple(args.walk or ()),
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    record = None if args.record is None else record_path(args.record)
    result = run_probe(cfg, intent, record=record)
    if args.json:
        print(json.dumps(json_safe(result), allow_nan=False))
    else:
        print(format_probe(result))
    return 0
