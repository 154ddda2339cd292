"""The command line never shows a traceback for a user's mistake; exit codes 0/1/2/130."""

import json
import os
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpteleop.assist import AdaptivePolicy
from mpteleop.cli import EXIT_FAILURE, EXIT_INTERRUPT, EXIT_OK, EXIT_USAGE, main
from mpteleop.diagnostics import probe
from mpteleop.primitives import MotionState, ground_library
from mpteleop.recording import save_run
from mpteleop.teleop import LoopConfig, TeleopLoop
from mpteleop.validators import figure_path

FAST = settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def run_cli(argv, capsys):
    """(exit status, stdout, stderr) of ``main(argv)``; argparse's SystemExit included."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return code, out, err


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """A small adaptive run saved with save_run."""
    lib = ground_library()
    loop = TeleopLoop(lib, AdaptivePolicy(), LoopConfig(change_threshold=0.0))
    loop.reset(MotionState.steady(lib.commands(50)[0]), seed=0)
    rng = np.random.default_rng(0)
    for k in range(30):
        loop.step(0.1 * k, np.array([0.3 + 0.1 * rng.normal()]))
    path = tmp_path_factory.mktemp("run") / "run.npz"
    save_run(loop.records, lib.space, path)
    return path


def _arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


# ------------------------------------------------------------------ exit codes
def test_usage_errors_exit_2(capsys, tmp_path):
    for argv in (
        [],
        ["nonsense"],
        ["primitives", "--bogus"],
        ["primitives", "--n", "0"],
        ["primitives", "--n", "x"],
        ["primitives", "--seed", "-1"],
        ["probe", "--noise", "-0.1"],
        ["probe", "--noise", "nan"],
        ["probe", "--omega", "inf"],
        ["probe", "--input-interval", "nan"],
        ["probe", "--bases", ","],
        ["plot", "belief", "r.npz", "--times"],
        ["plot", "belief", "r.npz", "--times", "nan"],
        ["plot", "belief", "r.npz", "--dim", "-1"],
        ["study", "quadrotor", "--trials", "0"],
        ["study", "quadrotor", "--max-duration", "-5"],
        ["study", "quadrotor", "--seed", "x"],
    ):
        code, _, err = run_cli(argv, capsys)
        assert code == EXIT_USAGE, (argv, err)
        assert "error" in err


def test_usage_errors_found_after_parsing_exit_2(capsys, tmp_path):
    cases = [
        (["probe", "--set", "features.window"], "NAME=VALUE"),
        (["probe", "--set", "nonsense=1"], "nonsense"),
        (["probe", "--set", "features.window=abc"], "features.window"),
        (["probe", "--set", "reward.sigma_r=-1"], "reward.sigma_r"),
        (["probe", "--set", "sigma_r=1"], "reward.sigma_r"),  # did you mean …
        (["probe", "--record", str(tmp_path)], "--record"),
        (["probe", "--input-interval", "0"], "input_interval"),
        (["probe", "--input-interval", "2"], "input_interval"),
        (["primitives", "--out", str(tmp_path / "fig.pdf")], "fig.pdf"),
        (["plot", "belief", "r.npz", "--out", str(tmp_path / "nodir")], "nodir"),
        (["study", "quadrotor", "--operators", "A,Q", "--out", str(tmp_path / "s")], "Q"),
    ]
    for argv, needle in cases:
        code, _, err = run_cli(argv, capsys)
        assert code == EXIT_USAGE, (argv, err)
        error, see = err.splitlines()  # the same two lines as argparse's usage errors
        assert error.startswith(f"mpteleop {argv[0]}: error:") and needle in error, (argv, err)
        assert see == f"see 'mpteleop {argv[0]} --help'"
        assert "--debug" not in err  # a usage error is not an internal error


def test_failures_exit_1_and_name_the_file(capsys, tmp_path):
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip at all")
    for argv, needle in (
        (["plot", "belief", str(tmp_path / "missing.npz")], "missing.npz"),
        (["plot", "subsample", str(garbage)], "garbage.npz"),
        (["plot", "belief", str(tmp_path)], str(tmp_path)),
    ):
        code, _, err = run_cli(argv + ["--out", str(tmp_path / "o.png")], capsys)
        assert code == EXIT_FAILURE and needle in err, (argv, err)
    assert not (tmp_path / "o.png").exists()


def test_interrupt_exits_130_and_internal_errors_exit_1(capsys, monkeypatch, tmp_path):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    def broken(*a, **k):
        raise ZeroDivisionError("a bug")

    import mpteleop.figures.primitives as figs

    monkeypatch.setattr(figs, "draw_primitives_figure", interrupted)
    code, _, err = run_cli(["primitives", "--out", str(tmp_path / "a.png")], capsys)
    assert code == EXIT_INTERRUPT and "interrupted" in err
    monkeypatch.setattr(figs, "draw_primitives_figure", broken)
    code, _, err = run_cli(["primitives", "--out", str(tmp_path / "a.png")], capsys)
    assert code == EXIT_FAILURE and "internal error: ZeroDivisionError: a bug" in err
    assert "--debug" in err
    # --debug shows the traceback
    code = main(["--debug", "primitives", "--out", str(tmp_path / "a.png")])
    err = capsys.readouterr().err
    assert code == EXIT_FAILURE and "Traceback" in err and "ZeroDivisionError" in err


def test_help_exits_0(capsys):
    for argv in (["--help"], ["plot", "--help"], ["study", "--help"]):
        code, out, _ = run_cli(argv, capsys)
        assert code == EXIT_OK and "usage" in out
    assert "Exit status" in run_cli(["--help"], capsys)[1]


# ------------------------------------------------------------------ --out for figures
def test_out_folder_writes_name_png_and_prints_the_real_path(capsys, tmp_path):
    folder = tmp_path / "figs"
    folder.mkdir()
    code, out, _ = run_cli(["primitives", "--out", str(folder), "--n", "3", "--steps", "1"], capsys)
    assert code == EXIT_OK
    assert out.strip() == f"wrote {folder / 'primitives.png'}"
    assert (folder / "primitives.png").stat().st_size > 1000
    assert not (tmp_path / "figs.png").exists()
    new = str(tmp_path / "new") + os.sep  # a trailing separator: a folder, created
    code, out, _ = run_cli(["primitives", "--out", new, "--n", "3", "--steps", "1"], capsys)
    assert code == EXIT_OK and (tmp_path / "new" / "primitives.png").exists()
    assert out.strip() == f"wrote {tmp_path / 'new' / 'primitives.png'}"


def test_plot_good_run_to_a_folder(capsys, tmp_path, run_file):
    for what in ("belief", "subsample"):
        code, out, _ = run_cli(["plot", what, str(run_file), "--out", str(tmp_path)], capsys)
        assert code == EXIT_OK and out.strip() == f"wrote {tmp_path / (what + '.png')}"


# ------------------------------------------------------------------ plot on bad run files
def test_plot_on_damaged_and_inconsistent_runs(capsys, tmp_path, run_file):
    good = _arrays(run_file)
    cases = {
        "truncated": run_file.read_bytes()[:300],
        "foreign": None,
    }
    for name, data in cases.items():
        path = tmp_path / f"{name}.npz"
        if data is None:
            np.savez(path, x=np.zeros(3))
        else:
            path.write_bytes(data)
        code, _, err = run_cli(["plot", "belief", str(path), "--out", str(tmp_path)], capsys)
        assert code == EXIT_FAILURE and f"{name}.npz" in err
    edits = {
        "no_belief": lambda a: a.pop("belief_0"),
        "no_stick": lambda a: a.pop("stick"),
        "short_t": lambda a: a.__setitem__("t", a["t"][:-1]),
        "nan_t": lambda a: a.__setitem__("t", a["t"] * np.nan),
        "wide_belief": lambda a: a.__setitem__("belief_0", a["belief_0"][:, :-1]),
        "str_index": lambda a: a.__setitem__("index", a["index"].astype(str)),
        "no_grid": lambda a: a.pop("grid_0"),
        "version": lambda a: a.__setitem__("format_version", np.array(7)),
    }
    for name, edit in edits.items():
        a = dict(good)
        edit(a)
        path = tmp_path / f"{name}.npz"
        np.savez(path, **a)
        for what in ("belief", "subsample"):
            argv = ["plot", what, str(path), "--out", str(tmp_path / "x.png")]
            code, _, err = run_cli(argv, capsys)
            assert code == EXIT_FAILURE and f"{name}.npz" in err, (name, err)


@given(
    edits=st.lists(
        st.tuples(
            st.integers(0, 10**6), st.sampled_from(["drop", "nan", "shape", "dtype", "flip"])
        ),
        min_size=1,
        max_size=3,
    ),
    what=st.sampled_from(["belief", "subsample"]),
)
@FAST
def test_plot_never_tracebacks_on_random_corruptions(capsys, tmp_path, run_file, edits, what):
    good = _arrays(run_file)
    keys = sorted(good)
    a = dict(good)
    raw = None
    for pos, kind in edits:
        k = keys[pos % len(keys)]
        if k not in a:
            continue
        if kind == "drop":
            del a[k]
        elif kind == "nan" and a[k].dtype.kind == "f" and a[k].size:
            v = a[k].copy()
            v.flat[pos % v.size] = np.nan
            a[k] = v
        elif kind == "shape":
            a[k] = a[k].reshape(-1)[1:]
        elif kind == "dtype":
            a[k] = a[k].astype("U5") if a[k].dtype.kind != "U" else np.zeros(3)
        elif kind == "flip":
            raw = pos
    path = tmp_path / "fuzzed.npz"
    np.savez(path, **a)
    if raw is not None:
        data = bytearray(path.read_bytes())
        data[raw % len(data)] ^= 0x5A
        path.write_bytes(bytes(data))
    code, _, err = run_cli(["plot", what, str(path), "--out", str(tmp_path / "f.png")], capsys)
    assert code in (EXIT_OK, EXIT_FAILURE)
    if code == EXIT_FAILURE:
        assert "fuzzed.npz" in err or "f.png" in err or "belief" in err, err


# ------------------------------------------------------------------ probe streams
@pytest.mark.parametrize("noise, omega", [(0.0, 0.9), (0.15, 3.5), (0.0, 3.5)])
def test_probe_constant_stream_with_a_single_input_event(noise, omega):
    """A stream that repeats one value (no noise, or an intent beyond the range, which
    saturates the stick) gives one input event; the figures are still computed."""
    cfg = probe.ProbeConfig(noise=noise, omega=omega, n_inputs=12)
    out = probe.constant_stream(cfg, probe.IntentConfig(), np.random.default_rng(0))
    assert out["n_input_events"] >= 1 and len(out["mass_within_5_steps"]) == out["n_input_events"]
    if noise == 0.0 or omega > 3.0:
        assert out["n_input_events"] == 1 if noise == 0.0 else out["n_input_events"] < 12
    json.dumps(out)


def test_probe_cli_with_noise_0_and_omega_beyond_the_range(capsys, monkeypatch, tmp_path):
    """The command end to end on the constant stream (the other streams, which take tens
    of seconds, are replaced by stubs here; they do not depend on --noise or --omega)."""
    monkeypatch.setattr(probe, "step_stream", lambda *a: {"stub": True})
    monkeypatch.setattr(probe, "ramp_stream", lambda *a: {"stub": True})
    monkeypatch.setattr(probe, "uniform_agreement", lambda *a: {"stub": True})
    record = tmp_path / "rec.npz"
    argv = ["probe", "--json", "--noise", "0", "--omega", "3.5", "--record", str(record)]
    code, out, _ = run_cli(argv, capsys)
    assert code == EXIT_OK
    res = json.loads(out)
    assert res["constant"]["n_input_events"] == 1
    code, out, _ = run_cli(["plot", "belief", str(record), "--out", str(tmp_path)], capsys)
    assert code == EXIT_OK


# ------------------------------------------------------------------ study config and resume
def test_config_file_not_utf8_is_named(capsys, tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("operators = ['Ä']\n".encode("latin-1"))
    code, _, err = run_cli(["study", "quadrotor", "--config", str(bad)], capsys)
    assert code == EXIT_USAGE and "latin1.toml" in err and "UTF-8" in err
    as_zip = tmp_path / "zip.json"
    with zipfile.ZipFile(as_zip, "w") as zf:
        zf.writestr("x", "y")
    code, _, err = run_cli(["study", "quadrotor", "--config", str(as_zip)], capsys)
    assert code == EXIT_USAGE and "zip.json" in err


def _study_argv(out):
    return [
        "study",
        "kinematic",
        "--scenarios",
        "lemniscate",
        "--operators",
        "B",
        "--conditions",
        "none",
        "--trials",
        "1",
        "--max-duration",
        "3",
        "--workers",
        "1",
        "--no-progress",
        "--out",
        str(out),
    ]


DAMAGES = {
    "truncated": lambda text: text[: len(text) // 2],
    "not-json": lambda text: "\x00\x01garbage",
    "no-result": lambda text: json.dumps(
        {k: v for k, v in json.loads(text).items() if k != "result"}
    ),
    "bad-metrics": lambda text: json.dumps({**json.loads(text), "metrics": [1, 2]}),
    "bad-array": lambda text: json.dumps(
        {**json.loads(text), "result": {**json.loads(text)["result"], "time": "x"}}
    ),
    "latin1": None,
}


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_damaged_trial_record_is_rerun_with_a_warning(capsys, tmp_path, damage):
    out = tmp_path / "study"
    code, _, _ = run_cli(_study_argv(out), capsys)
    assert code == EXIT_OK
    (record,) = (out / "trials").glob("*.json")
    original = json.loads(record.read_text())
    if DAMAGES[damage] is None:
        record.write_bytes('{"spec": "Ä"'.encode("latin-1"))
    else:
        record.write_text(DAMAGES[damage](record.read_text()))
    code, stdout, err = run_cli(_study_argv(out), capsys)
    assert code == EXIT_OK, err
    assert "1 run, 0 resumed" in stdout
    assert "warning" in err and record.name in err and "running the trial again" in err
    again = json.loads(record.read_text())
    assert again["result"] == original["result"]
    code, stdout, err = run_cli(_study_argv(out), capsys)  # now it resumes
    assert code == EXIT_OK and "0 run, 1 resumed" in stdout and "warning" not in err


# ------------------------------------------------------------------ random command lines
VOCAB = [
    "primitives",
    "probe",
    "plot",
    "study",
    "belief",
    "subsample",
    "quadrotor",
    "--n",
    "--steps",
    "--seed",
    "--noise",
    "--omega",
    "--set",
    "--bases",
    "--lwpr",
    "--times",
    "--dim",
    "--trials",
    "--workers",
    "--max-duration",
    "--operators",
    "--config",
    "--json",
    "--debug",
    "0",
    "-1",
    "3",
    "1e400",
    "nan",
    "x",
    "A,Q",
    "mode=global",
    "window=-3",
    "",
    "é",
    "--",
]


@given(argv=st.lists(st.sampled_from(VOCAB), max_size=7))
@FAST
def test_random_command_lines_never_traceback(capsys, monkeypatch, tmp_path, argv):
    """Parsing and validation of any command line: a usage error, a clear failure or a
    run (the expensive work is replaced by stubs that check what they were given)."""
    import mpteleop.figures.primitives as figs
    from mpteleop.study import runner

    calls = []

    def fake_figure(out, n, steps, seed):
        assert n >= 1 and steps >= 1 and seed >= 0
        calls.append("primitives")
        return figure_path(out, "primitives")

    def fake_probe(cfg, intent, record=None):
        assert cfg.noise >= 0 and np.isfinite(cfg.omega)
        calls.append("probe")
        return {"config": {}}

    monkeypatch.setattr(figs, "draw_primitives_figure", fake_figure)
    monkeypatch.setattr(probe, "run_probe", fake_probe)
    monkeypatch.setattr(probe, "format_probe", lambda res: "table")
    monkeypatch.setattr(runner, "run_study", lambda *a, **k: pytest.fail("study ran"))
    monkeypatch.chdir(tmp_path)
    if "study" in argv:
        argv = [*argv, "--out", str(tmp_path / "s"), "--workers", "1"]
        monkeypatch.setattr(
            runner, "run_study", lambda cfg, **k: (_ for _ in ()).throw(KeyboardInterrupt)
        )
    code, _, err = run_cli(argv, capsys)
    assert code in (EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPT), (argv, code, err)
    if code == EXIT_FAILURE:
        assert "internal error" not in err, (argv, err)
