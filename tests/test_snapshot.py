"""HDF5 snapshots: SWIFT-style layout, round trip, atomic writes, clear errors."""

import h5py
import numpy as np
import pytest

from protoimpact import units
from protoimpact.snapshot import Snapshot, SnapshotError, read_snapshot, write_snapshot


def _snap(n=50, seed=0):
    rng = np.random.default_rng(seed)
    fields = {
        "positions": rng.normal(size=(n, 3)), "velocities": rng.normal(size=(n, 3)),
        "masses": np.full(n, 1.0 / n), "h": rng.uniform(0.1, 0.2, n), "density": rng.uniform(0.1, 0.3, n),
        "pressure": rng.uniform(0, 1, n), "ids": np.arange(n, dtype=np.int64),
        "origin": (np.arange(n) >= n - 5).astype(np.int8),
    }
    return Snapshot(time=1.5 * units.T_P, fields=fields, parameters={"x": 0.6, "count": "h", "t_end": 14.3}, step=7)


def test_round_trip_keeps_every_field_bit_for_bit(tmp_path):
    snap = _snap()
    path = write_snapshot(tmp_path / "s.hdf5", snap)
    back = read_snapshot(path)
    assert back.time == snap.time and back.step == 7
    assert back.time_t_p == pytest.approx(1.5)
    for key, arr in snap.fields.items():
        np.testing.assert_array_equal(back[key], arr)
    assert back.parameters["x"] == 0.6 and back.parameters["count"] == "h"
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_layout_uses_swift_names_and_units(tmp_path):
    path = write_snapshot(tmp_path / "s.hdf5", _snap())
    with h5py.File(path) as f:
        for name in ("Coordinates", "Velocities", "Masses", "SmoothingLengths", "Densities", "Pressures",
                     "ParticleIDs", "Origin"):
            assert f"PartType0/{name}" in f
        assert f["Header"].attrs["NumPart_ThisFile"][0] == 50
        assert f["Units"].attrs["Unit length in cgs (U_L)"][0] == pytest.approx(6.371e8)
        assert f["Units"].attrs["Unit mass in cgs (U_M)"][0] == pytest.approx(5.972e27)
        assert "x" in f["Parameters"].attrs


def test_missing_file_and_non_hdf5_are_named(tmp_path):
    with pytest.raises(SnapshotError, match="no such snapshot"):
        read_snapshot(tmp_path / "nope.hdf5")
    bad = tmp_path / "bad.hdf5"
    bad.write_bytes(b"garbage" * 100)
    with pytest.raises(SnapshotError, match="bad.hdf5: not a readable HDF5"):
        read_snapshot(bad)


def test_truncated_file_is_an_error(tmp_path):
    path = write_snapshot(tmp_path / "s.hdf5", _snap(n=5000))
    data = path.read_bytes()
    cut = tmp_path / "cut.hdf5"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(SnapshotError, match="cut.hdf5"):
        read_snapshot(cut)


def test_missing_dataset_and_nan_are_named(tmp_path):
    snap = _snap()
    del snap.fields["velocities"]
    path = write_snapshot(tmp_path / "s.hdf5", snap)
    with pytest.raises(SnapshotError, match="PartType0/Velocities"):
        read_snapshot(path)
    snap = _snap()
    snap.fields["density"][3] = np.nan
    path = write_snapshot(tmp_path / "n.hdf5", snap)
    with pytest.raises(SnapshotError, match="Densities contains NaN"):
        read_snapshot(path)


def test_failed_write_leaves_no_file(tmp_path):
    snap = _snap()
    snap.fields["positions"] = np.array([object()] * 3)  # h5py cannot store this
    with pytest.raises(Exception):
        write_snapshot(tmp_path / "s.hdf5", snap)
    assert list(tmp_path.iterdir()) == []
