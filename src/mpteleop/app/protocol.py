"""A study protocol in one TOML file (``mpteleop experiment --protocol FILE``).

Every table and key is optional (the defaults are the paper's protocol); a key given on
the command line wins over the file::

    [study]
    out = "study-out"                 # the experiment folder (relative to this file)
    platform = "quadrotor"
    seed = 0                          # orders within blocks and trial seeds
    participants = ["P01", "P02", "P03", "P04", "P05"]   # participant i: Latin-square row i

    [protocol]
    scenarios = ["racetrack", "lemniscate"]
    conditions = ["none", "lowpass", "adaptive"]
    trials = 5                        # per scenario and condition
    practice = 1                      # per scenario at the start of each block
    max_duration = 120.0              # s per trial; omit for the scenario's
    axes = ["omega"]                  # or ["v_x", "v_z", "omega"]: three axes

    [breaks]
    rest_s = 60                       # least rest between condition blocks, s

    [questionnaire]
    kind = "nasa-tlx"                 # or "none"
    entry = "window"                  # or "terminal"

The values are checked as :class:`~mpteleop.app.experiment.ExperimentConfig` checks them,
with errors naming the file, the table and the key.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from mpteleop.app.experiment import ENTRIES, QUESTIONNAIRES, ExperimentConfig, ExperimentError
from mpteleop.app.toml_file import SettingsFileError, Table, read_toml

__all__ = ["load_protocol"]


def load_protocol(path: str | os.PathLike) -> dict[str, Any]:
    """The options a protocol file sets, as ``{dest: value}`` of ``mpteleop experiment``.

    ``participants`` (tuple of IDs) is among them when the file lists them.

    Raises
    ------
    SettingsFileError
        A missing file, malformed TOML, an unknown table or key, a bad value.
    """
    p = Path(path)
    top = Table(read_toml(p, "protocol"), str(p), ("study", "protocol", "breaks", "questionnaire"))
    out: dict[str, Any] = {}
    st = top.table("study", ("out", "platform", "seed", "participants"))
    if "out" in st:
        out["out"] = str(p.parent / st.text("out"))
    if "platform" in st:
        out["platform"] = st.text("platform")
    if "seed" in st:
        out["seed"] = st.integer("seed")
    if "participants" in st:
        ids = st.names("participants")
        if len(set(ids)) != len(ids):
            raise st.error("participants", "an ID is listed twice")
        for pid in ids:
            try:
                ExperimentConfig(pid, platform=out.get("platform", "quadrotor"))
            except ExperimentError as exc:
                raise st.error("participants", str(exc)) from None
        out["participants"] = ids
    pr = top.table(
        "protocol", ("scenarios", "conditions", "trials", "practice", "max_duration", "axes")
    )
    if "axes" in pr:
        out["axes"] = pr.names("axes")
    for key in ("scenarios", "conditions"):
        if key in pr:
            out[key] = list(pr.names(key))
    if "trials" in pr:
        out["trials"] = pr.integer("trials", 1)
    if "practice" in pr:
        out["practice"] = pr.integer("practice", 0)
    if "max_duration" in pr:
        out["max_duration"] = pr.number("max_duration")
    br = top.table("breaks", ("rest_s",))
    if "rest_s" in br:
        out["rest_s"] = br.number("rest_s", positive=False)
        if not 0 <= out["rest_s"] < 3600:
            raise br.error("rest_s", f"expected seconds in [0, 3600), got {out['rest_s']}")
    q = top.table("questionnaire", ("kind", "entry"))
    for key, dest, valid in (
        ("kind", "questionnaire", QUESTIONNAIRES),
        ("entry", "entry", ENTRIES),
    ):
        if key in q:
            value = q.text(key)
            if value not in valid:
                raise q.error(key, f"{value!r}; valid: {', '.join(valid)}")
            out[dest] = value
    try:  # the whole protocol as an experiment checks it (names against the registries)
        fields = (
            "scenarios",
            "conditions",
            "trials",
            "practice",
            "platform",
            "max_duration",
            "axes",
        )
        ExperimentConfig(
            "check",
            **{k: tuple(v) if isinstance(v, list) else v for k, v in out.items() if k in fields},
        )
    except ExperimentError as exc:
        raise SettingsFileError(f"{p}: {exc}") from None
    return out
