"""Faults: a full disk (the run's files, the sweep's catalogue), damaged checkpoints and
snapshots, workers that die, a cluster without workers, signals.  Nothing silent, nothing
lost: one line that says what happened, the records ('failed', never 'running' for a run
nobody runs), no temporary left, and a resume that continues bit for bit once the fault is gone."""

import errno
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from protoimpact.cli import main
from protoimpact.config import RunConfig, dump_toml
from protoimpact.run import RunError, RunFolder, resume_run
from protoimpact.snapshot import read_snapshot

# the run of tests/test_run.py: 1,000 particles, 4 snapshots (0 … 0.3 t_P), a checkpoint after each
SMALL = dict(particles=1000, relax_time=4.0, check_time=0.5, x=0.8, t_end=0.3, snapshot_every=0.1)
COMPARED = ("positions", "velocities", "h", "density", "pressure", "acc_hydro")


def _cli(*args):
    return [sys.executable, "-c", "import sys; from protoimpact.cli import main; sys.exit(main(sys.argv[1:]))", *args]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run, by the command line in a process of its own (as the faulty runs)."""
    root = tmp_path_factory.mktemp("faults")
    toml = root / "small.toml"
    toml.write_text(dump_toml(RunConfig(**SMALL)))
    out = root / "reference"
    subprocess.run(_cli("run", "--quiet", "--out", str(out), "--config", str(toml)), check=True, timeout=300)
    return RunFolder(out), toml


def _same_run(a: RunFolder, b: RunFolder) -> None:
    """Every snapshot and the history of b are those of a, bit for bit."""
    assert [p.name for p in a.snapshot_files()] == [p.name for p in b.snapshot_files()]
    for pa, pb in zip(a.snapshot_files(), b.snapshot_files()):
        sa, sb = read_snapshot(pa), read_snapshot(pb)
        assert sa.step == sb.step
        for key in COMPARED:
            np.testing.assert_array_equal(sa[key], sb[key], err_msg=f"{pb.name} {key}")
    assert a.history.read_text() == b.history.read_text()


def _temporaries(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob("*") if p.name.endswith(".tmp")]


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# --------------------------------------------------------------------------- a full disk
def _full_disk_at(monkeypatch, which: str, occurrence: int = 1):
    """protoimpact.files writes half of the ``occurrence``-th file whose name holds ``which``, then
    fails with ENOSPC, as a full disk does; every other write goes through."""
    from protoimpact import files

    real = files._write_all
    seen = {"n": 0}

    def write_all(fd, data):
        name = os.readlink(f"/proc/self/fd/{fd}")
        if which in Path(name).name:
            seen["n"] += 1
            if seen["n"] == occurrence:
                os.write(fd, bytes(data[: len(data) // 2]))
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(files, "_write_all", write_all)


@pytest.mark.parametrize("which, occurrence", [(".snapshot_0002.hdf5", 1), (".checkpoint.h5", 2),
                                               (".history.csv", 3)])
def test_a_full_disk_ends_the_run_in_one_line_and_resume_finishes_it_bitwise(reference, tmp_path, monkeypatch,
                                                                            capsys, which, occurrence):
    ref, toml = reference
    out = tmp_path / "run"
    with monkeypatch.context() as m:
        _full_disk_at(m, which, occurrence)
        assert main(["run", "--quiet", "--out", str(out), "--config", str(toml)]) == 1
    line = _one_line(capsys.readouterr().err)
    name = which.strip(".")
    assert "no space left on device" in line and str(out / "snapshots" / name if "snapshot" in name else out / name) in line
    assert f"protoimpact run --resume {out}" in line
    folder = RunFolder(out)
    info = folder.read_info()
    assert info["status"] == "failed" and "no space left on device" in info["error"] and name in info["error"]
    assert _temporaries(out) == []  # the half-written file is gone
    for path in folder.snapshot_files():  # and every file under a real name is whole
        read_snapshot(path)
    # space is back
    assert main(["run", "--quiet", "--resume", str(out)]) == 0
    assert folder.read_info()["status"] == "done" and "error" not in folder.read_info()
    _same_run(ref, folder)


def _user_namespaces() -> bool:
    """Whether this machine lets a process mount a tmpfs of its own (``unshare -rm``)."""
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=1m none /mnt || exit 1"],
                           capture_output=True)
    return probe.returncode == 0


_ON_A_SMALL_DISK = textwrap.dedent("""
    # in a mount namespace of its own: a 600 kB tmpfs, the command on it, then 64 MB and the command again
    import json, shutil, subprocess, sys
    from pathlib import Path

    mount, keep, first, again = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), json.loads(sys.argv[4])
    cli = [sys.executable, "-c", "import sys; from protoimpact.cli import main; sys.exit(main(sys.argv[1:]))"]
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=600k", "none", mount], check=True)
    one = subprocess.run(cli + first, capture_output=True, text=True)
    left = sorted(str(p.relative_to(mount)) for p in Path(mount).rglob("*"))
    shutil.copytree(mount, keep + "-full")
    subprocess.run(["mount", "-o", "remount,size=64m", mount], check=True)
    two = subprocess.run(cli + again, capture_output=True, text=True)
    shutil.copytree(mount, keep)
    print(json.dumps({"first": [one.returncode, one.stderr], "again": [two.returncode, two.stderr], "left": left}))
""")


def _on_a_small_disk(tmp_path, first, again):
    """Runs ``first`` on a 600 kB file system, then ``again`` once it has grown to 64 MB; returns
    (exit status, stderr) of both, the paths the first left, and the folders after each (copied
    out of the file system, which goes with its namespace)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    keep = tmp_path / "kept"
    script = tmp_path / "small_disk.py"
    script.write_text(_ON_A_SMALL_DISK)
    args = [a.replace("{disk}", str(mount)) for a in first], [a.replace("{disk}", str(mount)) for a in again]
    proc = subprocess.run(["unshare", "-rm", sys.executable, str(script), str(mount), str(keep),
                           json.dumps(args[0]), json.dumps(args[1])], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.splitlines()[-1])
    return result, Path(f"{keep}-full"), keep


@pytest.mark.skipif(not _user_namespaces(), reason="needs unshare -rm (user and mount namespaces) for a tmpfs")
def test_a_run_on_a_real_full_disk_fails_in_one_line_and_resumes_bitwise_when_it_has_room(reference, tmp_path):
    """The reported failure itself: the kernel's ENOSPC on a small tmpfs.  Before, HDF5 printed
    ~10 tracebacks and the process died of a segmentation fault (exit 139), run.json said
    'running' and a .snapshot_NNNN.hdf5.HOST-PID.tmp stayed behind."""
    ref, toml = reference
    result, full, kept = _on_a_small_disk(tmp_path, ["run", "--quiet", "--out", "{disk}/r", "--config", str(toml)],
                                          ["run", "--quiet", "--resume", "{disk}/r"])
    first_status, first_err = result["first"]
    assert first_status == 1, first_err
    line = _one_line(first_err)
    assert "no space left on device" in line and "/r/" in line
    assert not [p for p in result["left"] if p.endswith(".tmp")], result["left"]
    info = json.loads((full / "r" / "run.json").read_text())
    assert info["status"] == "failed" and "no space left on device" in info["error"]
    assert result["again"][0] == 0, result["again"][1]
    _same_run(ref, RunFolder(kept / "r"))


@pytest.mark.skipif(not _user_namespaces(), reason="needs unshare -rm (user and mount namespaces) for a tmpfs")
def test_a_sweep_on_a_real_full_disk_stops_in_one_line_and_goes_on_when_it_has_room(tmp_path):
    """The sweep's runs and its catalogue on a 600 kB disk: the sweep ends in one line (exit 1),
    no row stays 'running' and no run.json either, nothing half-written stays; with room, the
    same sweep finishes every run.  Before: a worker's segmentation fault, BrokenProcessPool, an
    uncaught sqlite3.OperationalError (database or disk is full) and rows left 'running'."""
    relax = tmp_path / "relax.toml"
    relax.write_text("relax_time = 4.0\ncheck_time = 0.5\n")
    args = ["sweep", "--quiet", "--out", "{disk}/s", "--x", "0.05,2.5", "--particles", "1000", "--t-end", "0.2",
            "--snapshot-every", "0.1", "--workers", "1", "--threads", "1", "--config", str(relax)]
    result, full, kept = _on_a_small_disk(tmp_path, args, args)
    status, err = result["first"]
    assert status == 1, err
    line = _one_line(err)
    assert "no space left on device" in line
    assert not [p for p in result["left"] if p.endswith(".tmp")], result["left"]
    db = sqlite3.connect(full / "s" / "catalog.sqlite")
    statuses = [r[0] for r in db.execute("SELECT status FROM runs")]
    db.close()
    assert "running" not in statuses and "failed" in statuses, statuses
    for record in (full / "s" / "runs").glob("*/run.json"):
        assert json.loads(record.read_text())["status"] != "running"
    assert result["again"][0] == 0, result["again"][1]
    db = sqlite3.connect(kept / "s" / "catalog.sqlite")
    assert [r[0] for r in db.execute("SELECT status FROM runs")] == ["done", "done"]
    db.close()


def test_a_full_disk_for_the_catalogue_is_one_line_naming_it(tmp_path):
    """SQLite's 'database or disk is full' (here: the database may not grow, PRAGMA max_page_count)."""
    from protoimpact.sweep.catalog import Catalog, CatalogWriteError

    catalog = Catalog(tmp_path / "catalog.sqlite")
    catalog.bind("digest", {})
    catalog.add(RunConfig(**SMALL), "run")
    pages = catalog.db.execute("PRAGMA page_count").fetchone()[0]
    catalog.db.execute(f"PRAGMA max_page_count = {pages}")
    with pytest.raises(CatalogWriteError, match=r"catalog.sqlite: no space left on device \(SQLite: database or disk "
                                                r"is full\)") as caught:
        catalog.mark_done(RunConfig(**SMALL).digest(), {"outcome": "merging", "blob": "x" * 100_000})
    assert caught.value.exit_status == 1
    catalog.close()


# --------------------------------------------------------------------------- damaged files
def _copy(folder: RunFolder, where: Path, status: str = "interrupted") -> RunFolder:
    shutil.copytree(folder.path, where)
    info = json.loads((where / "run.json").read_text())
    info["status"] = status
    (where / "run.json").write_text(json.dumps(info))
    return RunFolder(where)


def _flip_first_value(path: Path, dataset: str) -> None:
    """Flips exponent bits of the first value of ``dataset`` in the file's bytes (bit rot)."""
    import h5py

    with h5py.File(path, "r") as f:
        ds = f[dataset]
        offset = ds.id.get_chunk_info(0).byte_offset if ds.chunks else ds.id.get_offset()
    data = bytearray(path.read_bytes())
    data[offset + 7] ^= 0x30
    path.write_bytes(bytes(data))


def _rewrite(path: Path, dataset: str, value) -> None:
    """Overwrites ``dataset`` through HDF5 (which recomputes its Fletcher-32 checksums)."""
    import h5py

    with h5py.File(path, "a") as f:
        f[dataset][...] = value


@pytest.mark.parametrize("damage", ["exponent bits flipped in state/positions", "state/n_sph overwritten",
                                    "history overwritten", "next_snapshot changed"])
def test_a_damaged_checkpoint_is_refused_by_name_never_resumed(reference, tmp_path, damage):
    """Before, a checkpoint whose positions had flipped exponent bits, or whose n_sph had been
    overwritten, resumed silently to 'done' with a different result."""
    import h5py

    ref, _ = reference
    folder = _copy(ref, tmp_path / "run")
    path = folder.checkpoint
    if damage.startswith("exponent"):
        _flip_first_value(path, "state/positions")
    elif damage.startswith("state/n_sph"):
        _rewrite(path, "state/n_sph", 0)
    elif damage.startswith("history"):
        _rewrite(path, "history", 1.0)
    else:
        with h5py.File(path, "a") as f:
            f.attrs["next_snapshot"] = 1
    before = {p: p.read_bytes() for p in folder.path.rglob("*") if p.is_file() and p.name != ".lock"}
    with pytest.raises(RunError, match=f"corrupt checkpoint {path}: .*(checksum|Fletcher32).*refusing to resume"):
        resume_run(folder.path, quiet=True)
    assert before == {p: p.read_bytes() for p in folder.path.rglob("*") if p.is_file() and p.name != ".lock"}


def test_analyze_refuses_a_snapshot_with_flipped_bits(reference, tmp_path, capsys):
    ref, _ = reference
    path = tmp_path / "snapshot.hdf5"
    shutil.copy(ref.final_snapshot(), path)
    _rewrite(path, "PartType0/Coordinates", read_snapshot(path)["positions"] * 1.000001)
    assert main(["analyze", str(path)]) == 2
    assert f"{path}: its content does not match its checksum" in _one_line(capsys.readouterr().err)


def test_a_run_whose_final_snapshot_does_not_read_back_is_not_done(reference, tmp_path, monkeypatch, capsys):
    """A snapshot the disk did not keep whole (here: truncated right after it was written) is found
    before the run says 'done'; the last checkpoint precedes it, so the resumed run writes it again."""
    from protoimpact import run as runmod

    ref, toml = reference
    real = runmod.write_snapshot

    def write_and_lose_half(path, snap):
        real(path, snap)
        if path.name == "snapshot_0003.hdf5":  # the final one
            data = path.read_bytes()
            path.write_bytes(data[: len(data) // 2])
        return path

    out = tmp_path / "run"
    with monkeypatch.context() as m:
        m.setattr(runmod, "write_snapshot", write_and_lose_half)
        assert main(["run", "--quiet", "--out", str(out), "--config", str(toml)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "snapshot_0003.hdf5" in line and "unreadable" in line
    folder = RunFolder(out)
    assert folder.read_info()["status"] == "failed"
    assert main(["run", "--quiet", "--resume", str(out)]) == 0
    _same_run(ref, folder)


def test_a_snapshot_damaged_before_the_end_fails_the_run_it_belongs_to(reference, tmp_path):
    """Every snapshot, also those of an earlier session, is read back before 'done'."""
    ref, _ = reference
    folder = _copy(ref, tmp_path / "run", status="interrupted")
    first = folder.snapshot(0)
    first.write_bytes(first.read_bytes()[:1000])
    with pytest.raises(RunError, match="snapshot_0000.hdf5"):
        resume_run(folder.path, quiet=True)
    assert folder.read_info()["status"] == "failed"


# --------------------------------------------------------------------------- sweeps whose runs fail
SWEEP_BASE = dict(particles=1000, relax_time=4.0, check_time=0.5, t_end=0.4, snapshot_every=0.1)


class KilledWorker(Exception):
    """Stands for distributed.scheduler.KilledWorker (the executor knows it by its name)."""


class _DyingWorkers:
    """A stand-in Dask executor whose every worker dies running its run: the run folder is left
    as a killed process leaves it (run.json 'running'), the future holds KilledWorker."""

    name, slots = "stand-in cluster", None

    def submit(self, cfg, folder):
        from concurrent.futures import Future

        from protoimpact.config import from_dict
        from protoimpact.run import prepare_run_folder

        run = prepare_run_folder(folder)
        run.config.write_text(dump_toml(from_dict(cfg)))
        run.info.write_text(json.dumps({"status": "running"}))
        future = Future()
        future.set_exception(KilledWorker(f"attempted to run task {Path(folder).name} on 3 different workers"))
        return future

    def wait(self, futures):
        return list(futures)

    def describe(self, exc):
        from protoimpact.sweep.runner import _DaskExecutor

        return _DaskExecutor.describe(self, exc)

    def interrupt(self):
        pass

    def close(self):
        pass


def test_a_sweep_whose_runs_all_failed_exits_1_and_says_how_many(tmp_path, monkeypatch, capsys):
    """Before, every run of a sweep failing with KilledWorker left the sweep's exit status 0 and
    each run.json 'running'."""
    import protoimpact.sweep.runner as runner

    monkeypatch.setattr(runner, "_make_executor", lambda *args, **kwargs: _DyingWorkers())
    toml = tmp_path / "base.toml"
    toml.write_text("\n".join(f"{k} = {v}" for k, v in SWEEP_BASE.items()) + "\n")
    out = tmp_path / "s"
    assert main(["sweep", "--quiet", "--out", str(out), "--x", "0.05,2.5", "--config", str(toml)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert f"2 of 2 run(s) of the sweep in {out} failed" in line
    db = sqlite3.connect(out / "catalog.sqlite")
    rows = list(db.execute("SELECT status, error FROM runs"))
    db.close()
    assert [status for status, _ in rows] == ["failed", "failed"]
    assert all("KilledWorker" in error for _, error in rows)
    for record in (out / "runs").glob("*/run.json"):
        info = json.loads(record.read_text())
        assert info["status"] == "failed" and "workers died" in info["error"]
    assert len(list((out / "runs").glob("*/run.json"))) == 2


def _workers_of(pid: int) -> list[int]:
    """The process-pool workers among the children of process ``pid`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry.name))
    return found


_HOLD_LOCK = textwrap.dedent("""
    import fcntl, sys, time
    handle = open(sys.argv[1], "a+")
    fcntl.flock(handle, fcntl.LOCK_EX)
    print("held", flush=True)
    time.sleep(float(sys.argv[2]))
""")


@pytest.mark.parametrize("held_for, marked", [(0.4, True), (30.0, False)])
def test_a_lost_run_is_marked_once_its_dead_workers_lock_is_let_go(tmp_path, held_for, marked):
    """The pool sees a killed worker gone a moment before the kernel has closed the worker's lock on
    its run folder (CI, under load: run.json stayed 'running').  The coordinator waits that moment
    out; a lock that a live process keeps is left alone."""
    from protoimpact.run import record_lost_run

    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "run.json").write_text(json.dumps({"status": "running"}))
    holder = subprocess.Popen([sys.executable, "-c", _HOLD_LOCK, str(folder / ".lock"), str(held_for)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        t0 = time.monotonic()
        assert record_lost_run(folder, "its worker died", patience=2.0) is marked
        assert time.monotonic() - t0 < 3.0
    finally:
        holder.kill()
        holder.wait()
    info = json.loads((folder / "run.json").read_text())
    assert info == ({"status": "failed", "error": "its worker died"} if marked else {"status": "running"})


def test_a_worker_killed_with_its_run_fails_that_run_only_and_the_next_sweep_resumes_it(tmp_path):
    """kill -9 of the local pool's only worker while it runs (what the OOM killer does): that run
    is 'failed' in the catalogue and in its run.json, the sweep goes on with a new pool, exits 1
    and says how many failed; the next sweep resumes the run from its checkpoint."""
    toml = tmp_path / "base.toml"
    toml.write_text("\n".join(f"{k} = {v}" for k, v in SWEEP_BASE.items()) + "\n")
    out = tmp_path / "s"
    args = ["sweep", "--quiet", "--out", str(out), "--x", "0.05,2.5", "--workers", "1", "--threads", "1",
            "--config", str(toml)]
    proc = subprocess.Popen(_cli(*args), stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not list(out.glob("runs/*/snapshots/snapshot_0001.hdf5")):
        assert proc.poll() is None, "the sweep ended before its worker could be killed"
        assert time.monotonic() - t0 < 300
        time.sleep(0.05)
    workers = _workers_of(proc.pid)
    assert len(workers) == 1, workers
    os.kill(workers[0], 9)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    assert f"1 of 2 run(s) of the sweep in {out} failed" in _one_line(err)
    db = sqlite3.connect(out / "catalog.sqlite")
    rows = {folder: (status, error) for folder, status, error in db.execute("SELECT folder, status, error FROM runs")}
    db.close()
    failed = [folder for folder, (status, _) in rows.items() if status == "failed"]
    assert len(failed) == 1 and sorted(s for s, _ in rows.values()) == ["done", "failed"]
    assert "BrokenProcessPool" in rows[failed[0]][1]
    info = json.loads((out / "runs" / failed[0] / "run.json").read_text())
    assert info["status"] == "failed" and "worker process died" in info["error"]
    assert subprocess.run(_cli(*args), timeout=300).returncode == 0
    info = json.loads((out / "runs" / failed[0] / "run.json").read_text())
    assert info["status"] == "done" and info["resumed"]  # from its checkpoint, not from the start


def test_a_dask_cluster_without_workers_is_reported_and_stops_the_sweep(tmp_path, monkeypatch):
    """Before, a sweep whose only Dask worker had died waited for ever, without a word."""
    distributed = pytest.importorskip("distributed")
    from protoimpact.sweep import SweepSpec, run_sweep
    from protoimpact.sweep.runner import SweepStopped, _DaskExecutor

    monkeypatch.setattr(_DaskExecutor, "POLL", 0.5)
    messages = []
    out = tmp_path / "s"
    with distributed.LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        with pytest.raises(SweepStopped, match=r"has had no workers for [0-9]+ s: the sweep stopped with 1 run\(s\) "
                                               "unfinished"):
            run_sweep(SweepSpec(base=RunConfig(**SWEEP_BASE), x=(0.5,)), out, scheduler=cluster.scheduler_address,
                      progress=False, log=messages.append, worker_timeout=2.0)
    assert any("has no workers: waiting up to 2 s" in m for m in messages), messages
    db = sqlite3.connect(out / "catalog.sqlite")
    assert [r[0] for r in db.execute("SELECT status FROM runs")] == ["pending"]  # queued for the next sweep
    db.close()


@pytest.mark.parametrize("extra, problem", [
    (["--scheduler", "nonsense"], "is not a Dask scheduler address"),
    (["--adopt", "{missing}"], "no such summary file to adopt"),
    (["--adopt", "{garbage}"], "not a sweep summary"),
])
def test_a_sweep_refused_at_start_up_creates_nothing(tmp_path, capsys, extra, problem):
    """Before, these were refused after the sweep folder and its catalogue had been created."""
    pytest.importorskip("distributed")
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("a,b\n1,2\n")
    extra = [a.format(missing=tmp_path / "missing.csv", garbage=garbage) for a in extra]
    out = tmp_path / "s"
    assert main(["sweep", "--quiet", "--out", str(out), "--x", "0.5", "--particles", "1000", *extra]) == 2
    assert not out.exists()
    assert problem in _one_line(capsys.readouterr().err)
