"""The bottom layer: atomic text, JSON and HDF5 writes, the one JSON encoder, stale temporaries."""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from protoimpact.files import (atomic_hdf5, atomic_path, json_default, remove_stale_temporaries, write_json_atomic,
                               write_text_atomic)


def _dead_pid() -> int:
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True)
    return int(proc.stdout)


def test_text_and_json_are_written_whole(tmp_path):
    write_text_atomic(tmp_path / "a.txt", "hello\n")
    write_json_atomic(tmp_path / "b.json", {"x": np.float64(0.5), "n": np.int32(3), "v": np.arange(3), "p": Path("q")})
    assert (tmp_path / "a.txt").read_text() == "hello\n"
    assert json.loads((tmp_path / "b.json").read_text()) == {"x": 0.5, "n": 3, "v": [0, 1, 2], "p": "q"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.json"]


def test_strict_json_refuses_nan_and_leaves_no_file(tmp_path):
    with pytest.raises(ValueError):
        write_json_atomic(tmp_path / "c.json", {"x": float("nan")}, allow_nan=False)
    with pytest.raises(TypeError, match="not JSON serialisable"):
        json_default(object())
    assert list(tmp_path.iterdir()) == []


def test_an_hdf5_write_that_fails_leaves_neither_file_nor_temporary(tmp_path):
    with pytest.raises(RuntimeError):
        with atomic_hdf5(tmp_path / "x.h5") as f:
            f["a"] = np.arange(3)
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    with atomic_hdf5(tmp_path / "x.h5") as f:
        f["a"] = np.arange(3)
    with h5py.File(tmp_path / "x.h5") as f:
        assert f["a"][()].tolist() == [0, 1, 2]


def _temporary_of(path: Path, pid: int) -> Path:
    """What atomic_path gives ``path`` in the process ``pid`` of this host."""
    ours = atomic_path(path)
    return ours.with_name(ours.name.replace(f"-{os.getpid()}.tmp", f"-{pid}.tmp"))


def test_stale_temporaries_of_dead_writers_are_removed_and_live_ones_kept(tmp_path):
    dead = _temporary_of(tmp_path / "snapshot_0003.hdf5", _dead_pid())
    live = atomic_path(tmp_path / "run.json")  # this process: alive
    elsewhere = tmp_path / f".checkpoint.h5.otherhost-{_dead_pid()}.tmp"  # another host's: maybe alive there
    other = tmp_path / ".notes.tmp"  # not ours: no host and pid
    for path in (dead, live, elsewhere, other):
        path.write_text("partial")
    assert remove_stale_temporaries(tmp_path) == [dead]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, elsewhere.name, other.name])
    assert remove_stale_temporaries(tmp_path / "missing") == []


def test_resume_removes_what_a_killed_run_left_half_written(tmp_path):
    from protoimpact.config import RunConfig, dump_toml
    from protoimpact.run import RunFolder, resume_run

    folder = RunFolder(tmp_path / "run")
    folder.snapshots.mkdir(parents=True)
    folder.config.write_text(dump_toml(RunConfig(x=1.0, particles=1000)))
    folder.info.write_text(json.dumps({"status": "done"}))  # nothing to run: only the clean-up
    stale = _temporary_of(folder.snapshots / "snapshot_0001.hdf5", _dead_pid())
    stale.write_text("partial")
    resume_run(folder.path, quiet=True)
    assert not stale.exists() and os.listdir(folder.snapshots) == []
