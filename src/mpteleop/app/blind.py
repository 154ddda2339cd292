"""The blinded view of an experiment: a frame shows the vehicle's state, never the condition.

What differs between conditions is kept out of the participant's window; what the person
sees is a function of the state of the vehicle and the map, the same for every condition:

* the whole library fan from the current state in one grey (no offered set, no belief
  colours: ``none`` and ``lowpass`` offer the whole library, the assistance offers a
  subset, so an offered set would name the condition);
* among obstacles, the fan's primitives dimmed where the scenario's map blocks them, by the
  platform's own pruning rule checked for every condition alike
  (:class:`~mpteleop.app.obstacles.SafetyView` ``blind=True``), not by the policy's check
  (only ``nearest-safe`` and ``safety-scale`` prune);
* the executing primitive, the trail, the vehicle, its footprint and contacts, STOPPED
  while the stop primitive runs (a stop is what the vehicle does: a pruning condition
  stops more often, as the person would see on the vehicle itself), and no stop reason;
* a HUD of the trial's label, time, progress, lap time, distance to the path, with three
  axes the commanded speed and climb rate, and among obstacles clearance, contacts and the
  map's safe count (:data:`BLIND_HUD_KEYS`); not
  the condition and not the running input rate and steering entropy (the measures the
  conditions are compared on).

What cannot be hidden is the condition's effect on the motion itself: that is the
treatment. The experimenter sees the condition in the terminal or in the Foxglove live
view (``mpteleop experiment --experimenter-view``, ``--foxglove``).
"""

from __future__ import annotations

from dataclasses import replace

from mpteleop.app.snapshot import Snapshot

__all__ = ["BLIND_HUD_KEYS", "blind_snapshot"]

#: HUD values the participant sees (functions of the state, the map and the trial's label).
BLIND_HUD_KEYS = (
    "label",
    "distance_m",
    "distance_to_path_m",
    "progress",
    "lap_time_s",
    "clearance_m",
    "contacts",
    "n_safe",
    "speed_ms",
    "climb_ms",
)


def blind_snapshot(snap: Snapshot) -> Snapshot:
    """``snap`` with everything a condition decides removed (see the module docstring).

    The offered set and the belief are dropped and the HUD is cut to
    :data:`BLIND_HUD_KEYS`; ``safe`` must already be the map's check (a blind
    :class:`~mpteleop.app.obstacles.SafetyView`).
    """
    hud = {k: snap.hud[k] for k in BLIND_HUD_KEYS if k in snap.hud}
    return replace(snap, available=None, weights=None, hud=hud)
