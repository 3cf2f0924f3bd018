"""The `protoimpact` command: version, help, the benchmark's JSON, and Ctrl-C."""

import json
import signal
import subprocess
import sys
import textwrap

import pytest

from protoimpact import __version__
from protoimpact.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert __version__ in capsys.readouterr().out


def test_help_lists_bench(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "bench" in capsys.readouterr().out


def test_console_script_runs():
    out = subprocess.run(["protoimpact", "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and __version__ in out.stdout


def test_bench_json_has_the_agreed_keys(tmp_path, capsys):
    path = tmp_path / "bench.json"
    assert main(["bench", "--sizes", "600", "--steps", "2", "--sample", "50", "--json", str(path), "--quiet"]) == 0
    doc = json.loads(path.read_text())
    rows = doc["results"]
    assert {r["convention"] for r in rows} == {"paper", "2h"}
    for r in rows:
        for key in ("N", "step_s", "neighbours", "phases", "gravity_rms_error", "threads", "peak_rss_mib",
                    "gravity_interactions_per_particle"):
            assert key in r
        assert r["N"] == 600 and r["step_s"] > 0 and r["gravity_rms_error"] < 1e-2
        assert set(r["phases"]) == {"tree", "neighbours", "density", "hydro", "gravity", "integrate"}
    assert "step ms" in capsys.readouterr().out


def test_bench_rejects_bad_sizes(capsys):
    with pytest.raises(SystemExit) as e:
        main(["bench", "--sizes", "ten"])
    assert e.value.code == 2
    assert "sizes" in capsys.readouterr().err


def test_ctrl_c_stops_cleanly_between_steps():
    """SIGINT during advance_to raises KeyboardInterrupt at a step boundary; the state
    is intact and the run can continue."""
    script = textwrap.dedent("""
        import numpy as np, sys
        from protoimpact import engine
        rng = np.random.default_rng(0)
        n = 3000
        pos = rng.normal(size=(n, 3)) * 0.5
        sim = engine.Simulation(pos, np.zeros_like(pos), np.full(n, 1.0 / n), np.full(n, 0.1),
                                gamma=2.0, K=1.0)
        flag = []
        def cb(s):
            if not flag:
                print("running", flush=True)
                flag.append(1)
        try:
            sim.advance_to(1e9, callback=cb)
        except KeyboardInterrupt:
            ok = bool(np.isfinite(sim.positions).all()) and sim.steps > 0
            sim.step(1)
            print("clean" if ok else "broken", sim.steps, flush=True)
            sys.exit(0)
        print("never interrupted")
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "running"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert out.startswith("clean"), out + err
