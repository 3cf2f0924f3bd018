"""Aggregate analysis (SPEC §5–7): Table 1, Table 2's classes, synthetic snapshots with known
answers, SWIFT snapshots, bad input."""

import itertools
import json
import math

import numpy as np
import pytest

from protoimpact import engine
from protoimpact.analysis import (AnalysisError, AnalysisParams, ParticleSet, analyze, analyze_file,
                                  classify_orbit, hill_radius, mass_radius, orbit_from_state)
from protoimpact.analysis.report import format_table, to_jsonable
from protoimpact.paper import TABLE_2 as PAPER_TABLE_2
from protoimpact.polytrope import polytropic_k
from protoimpact.snapshot import SnapshotError

K4 = polytropic_k(4.0)
M0 = 1.06 / 21_200  # the paper's particle mass


# --------------------------------------------------------------------------- Table 1
def _orbit_for(s: bool, p: bool, u: bool):
    """(a, e) with the given P and U for contact 2, Hill radius 240."""
    if u:
        return (-5.0, 1.5) if p else (-0.5, 1.5)  # hyperbolas: q = |a|(e − 1) = 2.5 or 0.25
    return (10.0, 0.5) if p else (10.0, 0.9)      # q = 5 or 1, apocentre 15 or 19 < R_h


@pytest.mark.parametrize("s, p, u", list(itertools.product([True, False], repeat=3)))
def test_classify_orbit_reproduces_all_eight_rows_of_table_1(s, p, u):
    a, e = _orbit_for(s, p, u)
    expected = ("escaping" if (s and u) or (not s and p and u) else
                "bounded" if p and not u else "merging")
    assert classify_orbit(a, e, s, 2.0, 240.0) == expected
    # Table 1 read row by row
    table = {(True, True): "escaping", (False, True): "escaping"} if u else {}
    if not u:
        table = {(True, True): "bounded", (False, True): "bounded", (True, False): "merging", (False, False): "merging"}
    if u and not p and not s:
        table[(False, False)] = "merging"
    assert classify_orbit(a, e, s, 2.0, 240.0) == table.get((s, p), expected)


def test_leaving_the_hill_sphere_on_an_ellipse_is_escaping():
    # e < 1 but apocentre a(1 + e) > R_h
    assert classify_orbit(200.0, 0.5, True, 2.0, 240.0) == "escaping"
    assert classify_orbit(200.0, 0.5, False, 2.0, 240.0) == "escaping"  # P holds: q = 100


# (x, n_c, [(n, a, e, class)]) — the paper's Table 2 (protoimpact.paper)
TABLE_2 = [(x, c[0], [(n, a, e, cls) for _, n, _, _, a, e, cls in rows]) for x, (c, rows) in PAPER_TABLE_2.items() if rows]


@pytest.mark.parametrize("x, n_c, rows", TABLE_2)
def test_table_2_classes_follow_from_n_a_e_whatever_the_sign_of_r_dot_v(x, n_c, rows):
    m_c = n_c * M0
    r_c = mass_radius(m_c, 4.0)
    r_h = hill_radius(m_c)
    for n, a, e, cls in rows:
        contact = r_c + mass_radius(n * M0, 4.0)
        # the paper tabulates |a|; a < 0 for the hyperbolas
        signed_a = -a if e > 1 else a
        for away in (True, False):
            assert classify_orbit(signed_a, e, away, contact, r_h) == cls, (x, n, away)


def test_hill_radius_of_the_paper():
    assert hill_radius(1.06) == pytest.approx(240, rel=0.005)  # SPEC §5.5


def test_the_paper_quotes_r_c_plus_r_a_1_44_for_x_0_7():
    assert mass_radius(20498 * M0, 4.0) + mass_radius(699 * M0, 4.0) == pytest.approx(1.44, abs=0.005)


def test_classify_orbit_rejects_nonsense():
    with pytest.raises(ValueError, match="e must be"):
        classify_orbit(1.0, -0.1, True, 1.0, 240.0)
    with pytest.raises(ValueError, match="NaN"):
        classify_orbit(float("nan"), 0.5, True, 1.0, 240.0)
    with pytest.raises(ValueError, match="parabolic"):
        classify_orbit(math.inf, 1.0, True, 1.0, 240.0)


def test_orbit_from_state_matches_kepler():
    mu, a, e = 1.2, 7.0, 0.6
    q = a * (1 - e)
    v_q = math.sqrt(mu * (1 + e) / q)
    orb = orbit_from_state(np.array([q, 0, 0]), np.array([0, v_q, 0]), mu)
    assert orb.a == pytest.approx(a) and orb.e == pytest.approx(e)
    assert orb.pericentre == pytest.approx(q) and orb.apocentre == pytest.approx(a * (1 + e))
    hyp = orbit_from_state(np.array([q, 0, 0]), np.array([0, 1.5 * math.sqrt(2 * mu / q), 0]), mu)
    assert hyp.a < 0 and hyp.e > 1 and hyp.pericentre == pytest.approx(q)
    assert hyp.pericentre == pytest.approx(abs(hyp.a) * (hyp.e - 1))


# --------------------------------------------------------------------------- synthetic snapshots
def _ball(n, radius, rng):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * (radius * rng.random(n) ** (1 / 3))[:, None]


def _kepler_state(mu, a, e, r, receding):
    """Position on the x axis at distance r and the velocity of the conic (a, e) there."""
    p = a * (1 - e * e)
    cos_f = (p / r - 1) / e
    sin_f = math.sqrt(max(0.0, 1 - cos_f**2)) * (1 if receding else -1)
    h = math.sqrt(mu * p)
    v_r = mu / h * e * sin_f
    v_t = h / r
    return np.array([r, 0.0, 0.0]), np.array([v_r, v_t, 0.0])


@pytest.fixture(scope="module")
def synthetic():
    """A central body of 4,000 particles, three 150-particle clumps on a bounded, an escaping and
    a merging orbit at 25–40 R_t, and 20 lone particles; per-particle fields from the engine."""
    rng = np.random.default_rng(7)
    parts, vels, origin, truth = [], [], [], {}
    body = _ball(4000, 1.0, rng)
    parts.append(body)
    vels.append(np.zeros_like(body))
    origin.append(np.zeros(4000, int))
    m_c_guess = 4000 * M0
    clumps = {"bounded": (60.0, 0.5, 30.0, True), "escaping": (-30.0, 2.0, 40.0, True),
              "merging": (14.0, 0.95, 25.0, False)}
    start = 4000
    for k, (cls, (a, e, r, receding)) in enumerate(clumps.items()):
        mu = m_c_guess + 150 * M0
        x, v = _kepler_state(mu, a, e, r, receding)
        rot = np.array([[math.cos(2.1 * k), -math.sin(2.1 * k), 0], [math.sin(2.1 * k), math.cos(2.1 * k), 0], [0, 0, 1]])
        pos = rot @ x + _ball(150, 0.25, rng)
        parts.append(pos)
        vels.append(np.broadcast_to(rot @ v, (150, 3)) + rng.normal(scale=1e-4, size=(150, 3)))
        origin.append(np.ones(150, int))
        truth[cls] = set(range(start, start + 150))
        start += 150
    lone = []
    while len(lone) < 20:  # far from every clump and from each other
        d = rng.uniform(15, 50)
        u = rng.normal(size=3)
        u[2] *= 0.1
        cand = d * u / np.linalg.norm(u)
        if all(np.linalg.norm(cand - c) > 3 for c in lone) and all(
                np.min(np.linalg.norm(p - cand, axis=1)) > 3 for p in parts[1:]):
            lone.append(cand)
    parts.append(np.array(lone))
    vels.append(rng.normal(scale=0.3, size=(20, 3)))
    origin.append(np.r_[np.zeros(10, int), np.ones(10, int)])
    truth["lone"] = set(range(start, start + 20))
    pos = np.concatenate(parts)
    vel = np.concatenate(vels)
    n = len(pos)
    m = np.full(n, M0)
    h = np.r_[np.full(4000, 0.11), np.full(450, 0.12), np.full(20, 0.1)]
    f = engine.compute_fields(pos, vel, m, h, gamma=4.0, K=K4, gravity=False)
    ps = ParticleSet(positions=pos, velocities=vel, masses=m, h=f["h"], density=f["density"],
                     pressure=f["pressure"], sound_speed=f["sound_speed"], origin=np.concatenate(origin))
    return ps, truth


def test_synthetic_snapshot_membership_and_classes_are_recovered_exactly(synthetic):
    ps, truth = synthetic
    res = analyze(ps)
    label = res["_label"]
    assert res["central"]["n"] == 4000
    assert res["central"]["iterations"] >= 1
    assert len(res["aggregates"]) == 3
    for agg in res["aggregates"]:
        members = set(np.flatnonzero(label == agg["index"] - 1).tolist())
        cls = agg["class"]
        assert members == truth[cls], cls
        assert agg["n"] == 150 and agg["n_i"] == 150 and agg["n_t"] == 0
    assert set(np.flatnonzero(label < -1).tolist()) == truth["lone"]
    assert res["isolated"]["n"] == 20 and res["isolated"]["n_i"] == 10


def test_aggregate_orbits_are_the_ones_they_were_placed_on(synthetic):
    ps, _ = synthetic
    res = analyze(ps)
    by_class = {a["class"]: a for a in res["aggregates"]}
    assert by_class["bounded"]["a"] == pytest.approx(60.0, rel=0.05)
    assert by_class["bounded"]["e"] == pytest.approx(0.5, abs=0.02)
    assert by_class["escaping"]["e"] == pytest.approx(2.0, abs=0.05) and by_class["escaping"]["a"] < 0
    assert by_class["merging"]["pericentre"] < 1.5


def test_bookkeeping_partition_and_mass_split(synthetic):
    ps, _ = synthetic
    res = analyze(ps)
    label = res["_label"]
    n = len(ps.masses)
    counts = res["central"]["n"] + sum(a["n"] for a in res["aggregates"]) + res["isolated"]["n"]
    assert counts == n and len(label) == n
    red = res["redistribution"]
    assert red["M_m"] + red["M_b"] + red["M_e"] + red["M_iso"] == pytest.approx(1.0, abs=1e-12)
    tot = red["total"]
    assert tot["M_m"] + tot["M_b"] + tot["M_e"] + tot["M_iso"] == pytest.approx(1.0, abs=1e-12)
    assert red["M_b"] == pytest.approx(150 / 460) and red["M_e"] == pytest.approx(150 / 460)
    # angular momentum: the parts add up to the total by construction
    parts = red["L_m"] + red["L_b"] + red["L_e"] + red["L_aggregate_spins"] + red["L_isolated"] + red["L_rest"]
    assert parts == pytest.approx(red["L_total"], abs=1e-12)
    json.dumps(to_jsonable(res), allow_nan=False)
    text = format_table(res)
    assert "central body" in text and "outcome:" in text


def test_isolated_particles_classified_one_by_one(synthetic):
    """SPEC §7's optional split: each isolated particle's own orbit about the central body, as an
    aggregate of radius 0; the three parts add up to M_iso (impactor particles only)."""
    from protoimpact.analysis.orbits import classify_orbit, hill_radius, mass_radius, orbit_from_state

    ps, truth = synthetic
    res = analyze(ps)
    c = res["central"]
    r_c, v_c, m_c = np.array(c["position"]), np.array(c["velocity"]), c["mass"]
    expected = {"merging": 0.0, "bounded": 0.0, "escaping": 0.0}
    for j in sorted(truth["lone"]):
        if ps.origin[j] != 1:
            continue
        orb = orbit_from_state(ps.positions[j] - r_c, ps.velocities[j] - v_c, m_c + ps.masses[j])
        cls = classify_orbit(orb.a, orb.e, orb.moving_away, mass_radius(m_c, 4.0), hill_radius(m_c))
        expected[cls] += ps.masses[j] / res["impactor_mass"]
    split = res["redistribution"]["isolated_by_class"]
    assert split == pytest.approx({"M_m": expected["merging"], "M_b": expected["bounded"],
                                   "M_e": expected["escaping"]}, abs=1e-12)
    assert sum(split.values()) == pytest.approx(res["redistribution"]["M_iso"], abs=1e-12)
    # the lone particles move at ~0.5 (0.3 per axis), above the escape speed ≤ 0.16 at 15–50 R_t
    assert split["M_e"] == pytest.approx(10 / 460) and split["M_m"] == split["M_b"] == 0.0


def _close_clump(synthetic):
    """The synthetic central body plus a target-density lattice clump at rest at 3 R_t."""
    ps, _ = synthetic
    g = np.arange(-3, 4) * 0.15  # a lattice clump: no chance pair closer than its spacing
    lattice = np.stack(np.meshgrid(g, g, g), axis=-1).reshape(-1, 3)
    lattice = lattice[np.linalg.norm(lattice, axis=1) < 0.5]
    pos = np.concatenate([ps.positions[:4000], np.array([3.0, 0, 0]) + lattice])
    k = len(lattice)
    n = len(pos)
    vel = np.zeros((n, 3))
    h = np.full(n, 0.11)
    f = engine.compute_fields(pos, vel, np.full(n, M0), h, gamma=4.0, K=K4, gravity=False)
    return k, ParticleSet(positions=pos, velocities=vel, masses=np.full(n, M0), h=h, density=f["density"],
                          pressure=f["pressure"], sound_speed=f["sound_speed"], origin=np.zeros(n, int))


def test_clumps_too_close_to_the_central_body_stay_unlinked_by_eq_18(synthetic):
    """SPEC §5.3: the linking length shrinks with distance; a target-density clump at 3 R_t does
    not link by eq. 18, and with the paper's definition is reported as unlinked."""
    k, ps = _close_clump(synthetic)
    res = analyze(ps, AnalysisParams(unlinked="isolated"))
    assert res["aggregates"] == []
    assert res["isolated"]["n"] == k and res["isolated"]["n_unlinked"] > 0.8 * k


def test_contact_linking_recovers_the_close_clump_as_one_aggregate(synthetic):
    k, ps = _close_clump(synthetic)
    res = analyze(ps)  # default: unlinked particles grouped by SPH contact
    assert len(res["aggregates"]) == 1
    agg = res["aggregates"][0]
    assert agg["linking"] == "contact" and agg["n"] + res["isolated"]["n"] == k
    assert agg["n"] >= 0.8 * k and agg["distance"] == pytest.approx(3.0, abs=0.1)
    # at rest 3 R_t away: falls straight in
    assert agg["class"] == "merging"


def test_contact_groups_match_brute_force():
    from protoimpact.analysis.aggregates import contact_groups

    rng = np.random.default_rng(3)
    n = 300
    pos = rng.uniform(0, 3, size=(n, 3))
    vel = rng.normal(scale=0.02, size=(n, 3))
    h = rng.uniform(0.05, 0.2, n)
    m0 = 1e-3
    labels = contact_groups(pos, vel, h, m0, eps_v=2.0)
    parent = list(range(n))  # union–find over every pair

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for j, k in itertools.combinations(range(n), 2):
        r = np.linalg.norm(pos[j] - pos[k])
        if r < h[j] + h[k] and np.sum((vel[j] - vel[k]) ** 2) * r < 2.0 * m0:
            parent[find(j)] = find(k)
    roots = [find(j) for j in range(n)]
    same_ours = labels[:, None] == labels[None, :]
    same_brute = np.array(roots)[:, None] == np.array(roots)[None, :]
    np.testing.assert_array_equal(same_ours, same_brute)
    sizes = np.bincount(labels)
    assert np.all(np.diff(sizes) <= 0) and sizes.max() > 1  # ranked by size; some pairs do link


def test_vector_isolation_option_runs_and_differs_in_definition(synthetic):
    ps, _ = synthetic
    res = analyze(ps, AnalysisParams(isolation="vector"))
    assert res["params"]["isolation"] == "vector"
    assert res["central"]["n"] == 4000


# --------------------------------------------------------------------------- files
def test_swift_snapshot_in_cgs_gives_the_same_answer(synthetic, tmp_path, write_swift_layout):
    ps, truth = synthetic
    direct = analyze(ps)
    path = tmp_path / "swift.hdf5"
    write_swift_layout(path, ps, extra=("sound_speed",))  # km, 10^24 g, s
    for load in ({"impactor_material": 401}, {"impactor_ids": (4100, 4100 + 470)}):
        res = analyze_file(path, **load, r_t=1.0, m_t=1.0)
        assert [a["n"] for a in res["aggregates"]] == [a["n"] for a in direct["aggregates"]]
        assert [a["class"] for a in res["aggregates"]] == [a["class"] for a in direct["aggregates"]]
        np.testing.assert_array_equal(res["_label"], direct["_label"])
        assert res["central"]["mass"] == pytest.approx(direct["central"]["mass"], rel=1e-12)
    # without SoundSpeeds, c from γ
    path2 = tmp_path / "nosound.hdf5"
    write_swift_layout(path2, ps)  # SWIFT's planetary scheme writes no SoundSpeeds
    with pytest.raises(AnalysisError, match="give gamma"):
        analyze_file(path2, impactor_material=401)
    res = analyze_file(path2, impactor_material=401, gamma=4.0, r_t=1.0, m_t=1.0)
    np.testing.assert_array_equal(res["_label"], direct["_label"])


def test_bad_snapshots_are_named(synthetic, tmp_path, write_swift_layout):
    ps, _ = synthetic
    with pytest.raises(SnapshotError, match="no such snapshot"):
        analyze_file(tmp_path / "missing.hdf5")
    junk = tmp_path / "junk.hdf5"
    junk.write_bytes(b"\0" * 1000)
    with pytest.raises(SnapshotError, match="junk.hdf5: not a readable HDF5"):
        analyze_file(junk)
    nodens = tmp_path / "nodens.hdf5"
    write_swift_layout(nodens, ps, drop=("density",))
    with pytest.raises(SnapshotError, match="PartType0/Densities"):
        analyze_file(nodens, impactor_material=401)
    full = tmp_path / "full.hdf5"
    write_swift_layout(full, ps)
    with pytest.raises(AnalysisError, match="tell the target and impactor apart"):
        analyze_file(full)
    cut = tmp_path / "cut.hdf5"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    with pytest.raises(SnapshotError, match="cut.hdf5"):
        analyze_file(cut, impactor_material=401)


def test_an_impactor_selection_that_matches_none_or_all_particles_is_named(synthetic, tmp_path, write_swift_layout):
    ps, _ = synthetic
    path = tmp_path / "swift.hdf5"
    write_swift_layout(path, ps)  # ParticleIDs 100 … 100 + n − 1
    with pytest.raises(AnalysisError, match=r"selects none of the .* ParticleIDs 100 …"):
        analyze_file(path, impactor_ids=(0, 100))  # 0-based IDs where the file's start at 100
    with pytest.raises(AnalysisError, match="selects all of the"):
        analyze_file(path, impactor_ids=(0, 10**9))
    with pytest.raises(AnalysisError, match=r"MaterialIDs = 7 selects none .* MaterialIDs 400, 401"):
        analyze_file(path, impactor_material=7)


@pytest.mark.parametrize("load, problem", [
    ({"m_t": 0.0, "r_t": 1.0}, "m_t must be a finite number > 0"),
    ({"m_t": -1.0}, "m_t must be a finite number > 0"),
    ({"r_t": math.nan, "m_t": 1.0}, "r_t must be a finite number > 0"),
    ({"r_t": 1.0, "m_t": 1.0, "gamma": 1.0}, "gamma"),
    ({"r_t": 1.0, "m_t": 1.0, "l_ini": math.inf}, "l_ini must be finite"),
])
def test_bad_target_or_angular_momentum_values_are_named(synthetic, tmp_path, write_swift_layout, load, problem):
    ps, _ = synthetic
    path = tmp_path / "swift.hdf5"
    write_swift_layout(path, ps, extra=("sound_speed",))
    with pytest.raises(AnalysisError, match=problem):
        analyze_file(path, impactor_material=401, **load)


def test_no_central_body_and_nan_are_errors(synthetic):
    from protoimpact.analysis.aggregates import find_central_body

    ps, _ = synthetic
    rng = np.random.default_rng(0)
    two = np.concatenate([_ball(100, 0.3, rng) + [10, 0, 0], _ball(100, 0.3, rng) - [10, 0, 0]])
    with pytest.raises(AnalysisError, match="no particles inside 1.1"):
        find_central_body(two, np.ones(200), None, 1.1)
    bad = ps.positions.copy()
    bad[5, 1] = np.nan
    with pytest.raises(AnalysisError, match="positions contains NaN"):
        ParticleSet(positions=bad, velocities=ps.velocities, masses=ps.masses, h=ps.h, density=ps.density,
                    pressure=ps.pressure, sound_speed=ps.sound_speed, origin=ps.origin)


def _result(largest, aggregates=(), M_m=0.0, M_e=0.0):
    return {"largest": largest, "aggregates": list(aggregates), "impactor_mass": 1.0,
            "redistribution": {"M_m": M_m, "M_b": 0.0, "M_e": M_e, "M_iso": 0.0}}


def test_outcome_rules_in_order():
    from protoimpact.analysis import outcome_state

    agg = lambda cls, m: {"class": cls, "mass": m, "mass_impactor": m}  # noqa: E731
    assert outcome_state(_result(agg("escaping", 0.95), [agg("escaping", 0.95)], M_e=0.95)) == "passing"
    assert outcome_state(_result(agg("bounded", 0.8), [agg("bounded", 0.8)])) == "trapping"
    assert outcome_state(_result(agg("escaping", 0.7), [agg("escaping", 0.7)], M_m=0.3, M_e=0.7)) == "disruption escaping"
    assert outcome_state(_result(agg("merging", 0.5), [agg("merging", 0.5)], M_m=0.9)) == "multiple impact"
    assert outcome_state(_result(agg("bounded", 0.3), [agg("bounded", 0.3)], M_m=0.7)) == "multiple impact"
    # crumbs decide nothing: a 2 % escaping or bounded aggregate leaves a merger a merger
    assert outcome_state(_result(agg("escaping", 0.02), [agg("escaping", 0.02)], M_m=0.9, M_e=0.02)) == "merging"
    assert outcome_state(_result(agg("bounded", 0.02), [agg("bounded", 0.02)], M_m=0.9)) == "merging"
    assert outcome_state(_result(None, M_m=1.0)) == "merging"
    assert outcome_state(_result(None, M_m=0.3)) == "undetermined"


def test_analyze_command_writes_its_json_even_when_the_table_cannot_be_printed(synthetic, tmp_path,
                                                                               with_closed_stdout, write_swift_layout):
    """`protoimpact analyze snap --json out | head` closes stdout early; the file must survive."""
    from protoimpact.cli import main

    ps, _ = synthetic
    snap = tmp_path / "swift.hdf5"
    write_swift_layout(snap, ps, extra=("sound_speed",))
    out = tmp_path / "result.json"

    status = with_closed_stdout(main, ["analyze", str(snap), "--impactor-material", "401", "--target-radius", "1",
                                       "--target-mass", "1", "--json", str(out)])
    assert status != 0  # the broken pipe is reported, as an error
    saved = json.loads(out.read_text())
    assert saved["n"] == len(ps.masses) and len(saved["aggregates"]) == 3
