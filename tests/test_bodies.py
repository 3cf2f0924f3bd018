"""Particle bodies (SPEC §2): placement on Lane–Emden, relaxation, the cache."""

import math

import numpy as np
import pytest

from protoimpact import bodies
from protoimpact.bodies import BodyRequest, RelaxSettings, get_body, initial_smoothing_length, place_particles
from protoimpact.polytrope import Polytrope

TARGET = Polytrope.from_mass(1.0)


@pytest.mark.parametrize("gamma", [4.0, 2.0, 5.0 / 3.0])
def test_placement_follows_the_enclosed_mass_profile(gamma):
    body = Polytrope.from_mass(1.0, gamma=gamma)
    n = 3000
    pos = place_particles(body, n, seed=3)
    r = np.sort(np.linalg.norm(pos, axis=1))
    # the k-th particle by radius sits where the enclosed mass fraction is (k + 1/2)/n
    expected = body.radius_of_mass_fraction((np.arange(n) + 0.5) / n)
    np.testing.assert_allclose(r, expected, rtol=1e-9)
    assert abs(pos.mean(axis=0)).max() < 0.02 * body.radius  # no lopsided lattice


def test_placement_is_isotropic_and_seeded():
    a, b = place_particles(TARGET, 2000, seed=0), place_particles(TARGET, 2000, seed=1)
    assert not np.allclose(a, b)
    np.testing.assert_array_equal(a, place_particles(TARGET, 2000, seed=0))
    # second moments of an isotropic sphere are equal along every axis
    moments = (a**2).mean(axis=0)
    assert moments.max() / moments.min() < 1.05


def test_minimum_distance_between_placed_particles_is_lattice_like():
    from scipy.spatial import cKDTree

    pos = place_particles(TARGET, 2000)
    d, _ = cKDTree(pos).query(pos, k=2)
    spacing = (TARGET.mass / 2000 / TARGET.mean_density) ** (1 / 3)
    assert d[:, 1].min() > 0.3 * spacing  # no coincident or near-coincident particles


def test_initial_h_encloses_n_sph_neighbours_in_the_interior():
    from scipy.spatial import cKDTree

    n = 4000
    pos = place_particles(TARGET, n)
    h = initial_smoothing_length(TARGET, pos, 1.0 / n, 32, "h")
    inner = np.linalg.norm(pos, axis=1) < 0.5
    tree = cKDTree(pos)
    counts = np.array([len(tree.query_ball_point(p, hh)) - 1 for p, hh in zip(pos[inner], h[inner])])
    assert abs(np.median(counts) - 32) <= 4
    h2 = initial_smoothing_length(TARGET, pos, 1.0 / n, 32, "2h")
    np.testing.assert_allclose(h2, 0.5 * h)


def test_relaxed_body_is_static_and_follows_lane_emden():
    body = get_body(BodyRequest(n=2000, polytrope=TARGET))
    rep = body.report
    # residual motion of a static body, in the undamped check after relaxation
    assert rep["ekin_over_egrav_check_max"] < 1e-3
    # density profile inside 0.8 R (2,000 particles: h ≈ 0.25 R)
    assert rep["profile_max_error"] < 0.05
    assert abs(rep["central_density_change_check"]) < 0.03
    np.testing.assert_allclose(body.positions.mean(axis=0), 0.0, atol=1e-12)
    assert body.positions.shape == (2000, 3) and np.all(body.h > 0)
    assert math.isclose(body.particle_mass * 2000, 1.0)


def test_cache_returns_the_stored_body_without_relaxing(monkeypatch):
    req = BodyRequest(n=200, polytrope=Polytrope.from_mass(0.06, k=TARGET.k), seed=5,
                      relax=RelaxSettings(relax_time=2.0, check_time=0.5))
    first = get_body(req)
    monkeypatch.setattr(bodies, "relax", lambda *a, **k: pytest.fail("relaxed again despite the cache"))
    second = get_body(req)
    np.testing.assert_array_equal(first.positions, second.positions)
    np.testing.assert_array_equal(first.h, second.h)


def test_cache_key_changes_with_everything_that_shapes_a_body():
    base = BodyRequest(n=500, polytrope=TARGET)
    variants = [
        BodyRequest(n=501, polytrope=TARGET),
        BodyRequest(n=500, polytrope=Polytrope.from_mass(1.0, gamma=3.0)),
        BodyRequest(n=500, polytrope=Polytrope.from_mass(0.9)),
        BodyRequest(n=500, polytrope=Polytrope(1.0, 4.0, 11.0)),
        BodyRequest(n=500, polytrope=TARGET, engine={"n_sph": 40.0}),
        BodyRequest(n=500, polytrope=TARGET, engine={"count": "2h"}),
        BodyRequest(n=500, polytrope=TARGET, relax=RelaxSettings(relax_time=5.0)),
        BodyRequest(n=500, polytrope=TARGET, seed=1),
    ]
    digests = {base.digest()} | {v.digest() for v in variants}
    assert len(digests) == len(variants) + 1
    assert base.key()["version"]


def test_corrupt_cache_file_is_replaced(tmp_path, monkeypatch):
    monkeypatch.setenv("PROTOIMPACT_CACHE", str(tmp_path))
    req = BodyRequest(n=100, polytrope=Polytrope.from_mass(0.06, k=TARGET.k),
                      relax=RelaxSettings(relax_time=1.0, check_time=0.5))
    path = tmp_path / f"body-{req.digest()}.h5"
    path.write_bytes(b"not an hdf5 file")
    messages = []
    body = get_body(req, progress=messages.append)
    assert body.n == 100
    assert any("ignoring unreadable cached body" in m for m in messages)
    assert path.read_bytes()[:4] == b"\x89HDF"


def test_bad_body_requests_are_refused():
    with pytest.raises(ValueError, match="fewer particles than N_SPH"):
        BodyRequest(n=20, polytrope=TARGET)
    with pytest.raises(ValueError, match="do not belong"):
        BodyRequest(n=100, polytrope=TARGET, engine={"dt_max": 1.0})
    with pytest.raises(ValueError, match="damping_time"):
        RelaxSettings(damping_time=0)


def _interrupt_after(monkeypatch, calls: int, stage_sim_time: float = 0.0, error=KeyboardInterrupt):
    """Makes the next relaxation raise KeyboardInterrupt (as Ctrl-C would) in its step callback
    after ``calls`` steps taken beyond ``stage_sim_time``."""
    original = bodies.Simulation.advance_to
    seen = {"n": 0}

    def advance_to(self, t_end, callback=None, every=1):
        def cb(sim):
            if sim.time > stage_sim_time:
                seen["n"] += 1
                if seen["n"] == calls:
                    raise error
            return callback(sim) if callback else True
        return original(self, t_end, cb, every)

    monkeypatch.setattr(bodies.Simulation, "advance_to", advance_to)


@pytest.mark.parametrize("stage", ["damped", "check"])
def test_interrupted_relaxation_resumes_bit_for_bit(tmp_path, monkeypatch, stage):
    monkeypatch.setenv("PROTOIMPACT_CACHE", str(tmp_path / "plain"))
    req = BodyRequest(n=300, polytrope=Polytrope.from_mass(0.06, k=TARGET.k), seed=3,
                      relax=RelaxSettings(relax_time=2.0, check_time=1.0))
    plain = get_body(req)
    t_dyn = plain.report["t_dyn"]

    cache = tmp_path / "interrupted"
    monkeypatch.setenv("PROTOIMPACT_CACHE", str(cache))
    partial = cache / f".body-{req.digest()}.partial.h5"
    with monkeypatch.context() as m:
        _interrupt_after(m, calls=3, stage_sim_time=0.0 if stage == "damped" else 2.0 * t_dyn)
        with pytest.raises(KeyboardInterrupt):
            get_body(req)
    assert partial.exists() and not (cache / f"body-{req.digest()}.h5").exists()
    import h5py
    with h5py.File(partial) as f:
        assert f.attrs["stage"] == stage
    messages = []
    resumed = get_body(req, progress=messages.append)
    assert any(m.startswith("resuming the") for m in messages)
    assert not partial.exists()  # finished: the cache entry replaces it
    np.testing.assert_array_equal(resumed.positions, plain.positions)
    np.testing.assert_array_equal(resumed.h, plain.h)
    np.testing.assert_array_equal(resumed.density, plain.density)
    for key in ("relax_steps", "check_steps", "ekin_over_egrav_check_max", "central_density_change_check",
                "drift_rms_over_spacing_check", "profile_max_error"):
        assert resumed.report[key] == plain.report[key], key


def test_unusable_partial_relaxation_is_ignored(tmp_path, monkeypatch):
    monkeypatch.setenv("PROTOIMPACT_CACHE", str(tmp_path))
    req = BodyRequest(n=100, polytrope=Polytrope.from_mass(0.06, k=TARGET.k),
                      relax=RelaxSettings(relax_time=1.0, check_time=0.5))
    partial = tmp_path / f".body-{req.digest()}.partial.h5"
    partial.write_bytes(b"\x89HDF garbage")
    messages = []
    body = get_body(req, progress=messages.append)
    assert body.n == 100 and any("ignoring the unusable partial relaxation" in m for m in messages)
    assert not partial.exists()


def test_crashed_relaxation_goes_on_from_its_last_periodic_save(tmp_path, monkeypatch):
    req = BodyRequest(n=300, polytrope=Polytrope.from_mass(0.06, k=TARGET.k), seed=4,
                      relax=RelaxSettings(relax_time=2.0, check_time=0.5))
    plain = bodies.relax(req)
    partial = tmp_path / "partial.h5"
    with monkeypatch.context() as m:  # a crash (not Ctrl-C): only the periodic saves survive
        _interrupt_after(m, calls=5, error=MemoryError)
        with pytest.raises(MemoryError):
            bodies.relax(req, partial=partial, save_every=0.0)
    assert partial.exists()
    resumed = bodies.relax(req, partial=partial)
    np.testing.assert_array_equal(resumed.positions, plain.positions)
    np.testing.assert_array_equal(resumed.density, plain.density)


def test_a_cached_body_changed_after_it_was_written_is_relaxed_again_not_trusted(tmp_path, monkeypatch):
    """Positions rewritten through HDF5 (which recomputes its own Fletcher-32 checksums) are found
    by the file's content digest; so are changed positions in a partial relaxation."""
    import h5py

    monkeypatch.setenv("PROTOIMPACT_CACHE", str(tmp_path))
    req = BodyRequest(n=100, polytrope=Polytrope.from_mass(0.06, k=TARGET.k),
                      relax=RelaxSettings(relax_time=1.0, check_time=0.5))
    body = get_body(req)
    path = tmp_path / f"body-{req.digest()}.h5"
    with h5py.File(path, "a") as f:
        f["positions"][0] = [9.0, 9.0, 9.0]
    messages = []
    again = get_body(req, progress=messages.append)
    assert any("ignoring unreadable cached body" in m and "checksum" in m for m in messages), messages
    np.testing.assert_array_equal(again.positions, body.positions)

    partial = tmp_path / "partial.h5"
    with monkeypatch.context() as m:
        _interrupt_after(m, calls=3)
        with pytest.raises(KeyboardInterrupt):
            bodies.relax(req, partial=partial)
    with h5py.File(partial, "a") as f:
        f["state/positions"][0] = [9.0, 9.0, 9.0]
    messages = []
    resumed = bodies.relax(req, progress=messages.append, partial=partial)
    assert any("ignoring the unusable partial relaxation" in m and "checksum" in m for m in messages), messages
    np.testing.assert_array_equal(resumed.positions, body.positions)  # relaxed from the start again


def test_a_full_cache_disk_costs_the_cache_entry_not_the_body(tmp_path, monkeypatch):
    from protoimpact.files import DiskFull

    monkeypatch.setenv("PROTOIMPACT_CACHE", str(tmp_path))

    def full(path, *args):
        raise DiskFull(path)

    monkeypatch.setattr(bodies, "_write_body", full)
    req = BodyRequest(n=100, polytrope=Polytrope.from_mass(0.06, k=TARGET.k),
                      relax=RelaxSettings(relax_time=1.0, check_time=0.5))
    messages = []
    body = get_body(req, progress=messages.append)
    assert body.n == 100 and "cache" not in body.report
    assert any("could not be stored in the cache" in m and "no space left on device" in m for m in messages)
