"""The published numbers of Nouda, Emori & Nakazawa (2009) that a reproduction is measured
against (SPEC §9), in one place: Table 2, Table 3, the phase boundaries of Fig. 8."""

from __future__ import annotations

__all__ = ["TABLE_2", "TABLE_3", "PHASE_BOUNDARIES", "IV_V_BRACKET", "TABLE_2_CASES", "IMPACTOR_PARTICLES"]

#: the impactor's share of the paper's 21,200 particles (Sec. 2.3: 20,000 + 1,200)
IMPACTOR_PARTICLES = 1_200

#: x → (central body (n, n_t, n_i), [(index, n, n_t, n_i, |a| [R_t], e, class), …]) — Table 2.
#: The paper tabulates |a|; for e > 1 the semi-major axis is negative.
TABLE_2: dict[float, tuple[tuple[int, int, int], list[tuple[int, int, int, int, float, float, str]]]] = {
    0.05: ((21200, 20000, 1200), []),
    0.60: ((20960, 19996, 964), [
        (1, 30, 0, 30, 8.1, 0.824, "bounded"), (2, 15, 0, 15, 69.5, 0.978, "bounded"),
        (3, 6, 0, 6, 19.9, 1.108, "escaping"), (4, 4, 0, 4, 8.4, 1.286, "escaping"),
        (5, 2, 0, 2, 11.5, 1.185, "escaping"), (6, 2, 0, 2, 53.2, 1.038, "escaping")]),
    0.70: ((20498, 19975, 523), [(1, 699, 25, 674, 6.3, 0.783, "merging"), (2, 2, 0, 2, 4.3, 0.923, "merging")]),
    1.35: ((20258, 20000, 258), [
        (1, 871, 0, 871, 83.9, 1.029, "escaping"), (2, 4, 0, 4, 9.3, 3.328, "escaping"),
        (3, 3, 0, 3, 7.8, 2.559, "escaping"), (4, 3, 0, 3, 7.9, 2.297, "escaping"),
        (5, 2, 0, 2, 4.9, 2.623, "escaping")]),
    1.75: ((20003, 20000, 3), [(1, 1188, 0, 1188, 48.5, 0.946, "bounded")]),
    2.50: ((20000, 20000, 0), [(1, 1200, 0, 1200, 1198.2, 0.997, "escaping")]),
}
TABLE_2_CASES = tuple(TABLE_2)

#: Table 3: M → (f₁, f₂)
TABLE_3 = {"M_m": (1.17, 0.96), "M_m+M_b": (2.98, 1.54)}

#: the phase boundaries along x that Sec. 3.3's text states (I|II, II|III, III|IV): "phase I (where
#: r_min is smaller than 0.65(R_t + R_i))", "phase III (i.e., 1.0 ≤ r_min/(R_t + R_i) ≤ 1.5)".  The
#: text gives no IV|V value (only Fig. 8 shows it); Table 2's cases bracket it: see IV_V_BRACKET.
PHASE_BOUNDARIES = (0.65, 1.0, 1.5)

#: the IV|V boundary lies between these x: 1.75 is trapping, 2.5 passing (Table 2)
IV_V_BRACKET = (1.75, 2.5)
