"""Atomic writes leave either the new file or the old one, and never a temporary file."""

import pytest

from mpteleop.atomic import atomic_write


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_a_write_replaces_the_file_whole(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with atomic_write(target) as f:
        f.write("new")
        assert target.read_text() == "old"  # not visible before the rename
    assert target.read_text() == "new" and _leftovers(tmp_path) == []
    with atomic_write(tmp_path / "b.bin", "wb") as f:
        f.write(b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"


def test_a_failed_write_keeps_the_old_file_and_leaves_nothing(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(target) as f:
        f.write("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old" and _leftovers(tmp_path) == []
    folder = tmp_path / "is_a_folder"
    folder.mkdir()
    with pytest.raises(OSError), atomic_write(folder) as f:
        f.write("x")
    assert folder.is_dir() and _leftovers(tmp_path) == []
    with pytest.raises(ValueError, match="mode"):
        with atomic_write(target, "a"):
            pass


def test_a_study_whose_csv_path_is_a_folder_fails_and_leaves_no_temporary_file(tmp_path, capsys):
    from mpteleop.cli import main

    out = tmp_path / "study"
    (out / "trials.csv").mkdir(parents=True)
    argv = ["study", "kinematic", "--scenarios", "lemniscate", "--operators", "B"]
    argv += ["--conditions", "none", "--trials", "1", "--max-duration", "2", "--workers", "1"]
    rc = main([*argv, "--no-progress", "--out", str(out)])
    assert rc == 1
    assert "trials.csv" in capsys.readouterr().err
    assert [p.name for p in out.iterdir() if p.name.startswith(".trials.csv")] == []
