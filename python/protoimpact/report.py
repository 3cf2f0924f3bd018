"""The science outputs of a sweep, from its catalogue: summary.csv, figures (PNG + PDF), phase
boundaries, Table 3 (f₁, f₂), and one self-contained HTML report (issue 5, SPEC §7–8)."""

from __future__ import annotations

import base64
import csv
import html
import io
import json
from pathlib import Path
from typing import Any

from . import __version__
from .analysis.outcome import NOT_COLLIDED, phase_spans
from .crosssection import cross_section_factors, effective_radius_factor
from .paper import IV_V_BRACKET
from .paper import TABLE_3 as PAPER_TABLE_3
from .plots import sweep_figures as sf
from .sweep.catalog import RESULT_COLUMNS, Catalog

__all__ = ["build_report", "PAPER_TABLE_3", "INTEGRATION_RULE"]

INTEGRATION_RULE = ("m(x) piecewise linear between the sampled x, m = 1 on [0, x_min] and m = 0 beyond x_max; "
                    "f₁ = 2∫m x dx and f₂ = ∫m dx integrated exactly for that interpolant (SPEC §8).")
SUMMARY_COLUMNS = ("x", "mass_ratio", "vinf", "gamma", "particles", "status", "outcome", *RESULT_COLUMNS,
                   "wall_time_s", "steps", "origin", "depth", "folder", "error")


def _groups(rows) -> dict[tuple, list]:
    out: dict[tuple, list] = {}
    for r in rows:
        out.setdefault((r["mass_ratio"], r["vinf"], r["gamma"]), []).append(r)
    for members in out.values():
        members.sort(key=lambda r: r["x"])
    return out


def _boundaries(members) -> list[dict[str, Any]]:
    """Phase boundaries between x neighbours of different outcome (runs that ended before their
    collision are no neighbours: they say nothing of a phase)."""
    members = [r for r in members if r["outcome"] != NOT_COLLIDED]
    out = []
    for a, b in zip(members, members[1:]):
        if a["outcome"] != b["outcome"]:
            out.append({"between": [a["x"], b["x"]], "x": 0.5 * (a["x"] + b["x"]),
                        "uncertainty": 0.5 * (b["x"] - a["x"]), "from": a["outcome"], "to": b["outcome"]})
    return out


def _png_data(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()


def build_report(sweep_dir: str | Path) -> dict[str, Path]:
    """Writes summary.csv, figures/, results.json and report.html into the sweep folder."""
    from .files import write_json_atomic, write_text_atomic

    root = Path(sweep_dir)
    cat_path = root / "catalog.sqlite"
    if not cat_path.is_file():
        raise FileNotFoundError(f"{root} is not a sweep folder (no catalog.sqlite)")
    catalog = Catalog(cat_path)
    try:
        rows = catalog.rows()
        meta = catalog.meta()
    finally:
        catalog.close()
    if not rows:
        raise ValueError(f"{root}: the catalogue holds no runs")

    # summary.csv
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for r in rows:
        w.writerow([r[c] for c in SUMMARY_COLUMNS])
    write_text_atomic(root / "summary.csv", buf.getvalue())

    figdir = root / "figures"
    figdir.mkdir(exist_ok=True)
    done = [r for r in rows if r["status"] == "done"]
    results: dict[str, Any] = {"version": __version__, "groups": [], "integration_rule": INTEGRATION_RULE,
                               "paper_table_3": PAPER_TABLE_3}
    figures: list[tuple[str, Path]] = []
    for (q, v, g), members in _groups(done).items():
        tag = f"q{q:g}-v{v:g}-g{g:g}"
        x = [r["x"] for r in members]
        states = [r["outcome"] for r in members]
        series = {c: [r[c] if r[c] is not None else float("nan") for r in members] for c in RESULT_COLUMNS}
        for name, maker in (("fig8-mass", sf.figure_mass), ("fig9-angular-momentum", sf.figure_angular_momentum),
                            ("fig10-largest", sf.figure_largest)):
            paths = sf.save(maker(x, series, states, paper_boundaries=(q, v, g) == (0.06, 0.0, 4.0)),
                            figdir / f"{name}-{tag}")
            figures.append((f"{name} (M_i/M_t = {q:g}, v∞/v_esc = {v:g}, γ = {g:g})", paths[0]))
        table3 = {}
        # Table 3 integrates outcomes: a run that ended before its collision has none
        met = [k for k, state in enumerate(states) if state != NOT_COLLIDED]
        if met:
            x_met = [x[k] for k in met]
            f_m = cross_section_factors(x_met, [series["M_m"][k] for k in met])
            f_mb = cross_section_factors(x_met, [series["M_m"][k] + series["M_b"][k] for k in met])
            table3 = {"M_m": {"f1": f_m[0], "f2": f_m[1], "sqrt_f1": effective_radius_factor(f_m[0])},
                      "M_m+M_b": {"f1": f_mb[0], "f2": f_mb[1], "sqrt_f1": effective_radius_factor(f_mb[0])}}
        results["groups"].append({"mass_ratio": q, "vinf": v, "gamma": g, "n_runs": len(members),
                                  "phases": [list(s) for s in phase_spans(x, states)],
                                  "boundaries": _boundaries(members), "table3": table3,
                                  "not_collided": [r["x"] for r in members if r["outcome"] == NOT_COLLIDED]})
    # beyond the paper: maps over (x, mass ratio | v_∞ | γ) when the sweep varies them
    for axis, label in (("mass_ratio", "$M_i/M_t$"), ("vinf", r"$v_\infty/v_{esc}$"), ("gamma", r"$\gamma$")):
        if len({r[axis] for r in done}) > 1:
            paths = sf.save(sf.figure_map(done, axis, label), figdir / f"map-{axis}")
            figures.append((f"map over x and {axis}", paths[0]))
    write_json_atomic(root / "results.json", results)
    html_path = root / "report.html"
    write_text_atomic(html_path, _html(meta, rows, results, figures))
    return {"summary": root / "summary.csv", "report": html_path, "results": root / "results.json",
            "figures": figdir}


def _table(headers, rows) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _html(meta: dict[str, str], rows, results: dict[str, Any], figures) -> str:
    spec = json.loads(meta.get("spec", "{}"))
    base = spec.get("base", {})
    parts = [f"<h1>protoimpact sweep report</h1><p>protoimpact {html.escape(__version__)} · catalogue created "
             f"{html.escape(meta.get('created', '?'))} · {len(rows)} runs "
             f"({sum(r['status'] == 'done' for r in rows)} done, {sum(r['status'] == 'failed' for r in rows)} failed)</p>"]
    parts.append("<h2>Runs</h2>" + _table(
        ("x", "M_i/M_t", "v∞/v_esc", "γ", "N", "status", "outcome", "M_m", "M_b", "M_e", "L_m", "L_b", "L_e",
         "largest M/M_i", "wall s"),
        [(r["x"], r["mass_ratio"], r["vinf"], r["gamma"], r["particles"], r["status"], r["outcome"], r["M_m"],
          r["M_b"], r["M_e"], r["L_m"], r["L_b"], r["L_e"], r["largest_mass"], r["wall_time_s"]) for r in rows]))
    for grp in results["groups"]:
        title = f"M_i/M_t = {grp['mass_ratio']:g}, v∞/v_esc = {grp['vinf']:g}, γ = {grp['gamma']:g}"
        parts.append(f"<h2>Phases and boundaries — {html.escape(title)}</h2>")
        parts.append(_table(("from x", "to x", "phase"), grp["phases"]))
        if grp["boundaries"]:
            parts.append(_table(("boundary x", "± (half gap)", "from", "to"),
                                [(b["x"], b["uncertainty"], b["from"], b["to"]) for b in grp["boundaries"]]))
        if grp["not_collided"]:
            parts.append(f"<p><b>{len(grp['not_collided'])} run(s) ended before the collision</b> (outcome "
                         f"'{NOT_COLLIDED}', at x = {', '.join(f'{v:g}' for v in grp['not_collided'])}): their "
                         "t_end is too short; they count in no phase boundary and not in Table 3.</p>")
        paper_case = (grp["mass_ratio"], grp["vinf"], grp["gamma"]) == (0.06, 0.0, 4.0)
        if paper_case:
            parts.append("<p>Paper (Sec. 3.3): boundaries at x = " + ", ".join(f"{b:g}" for b in sf.PAPER_BOUNDARIES)
                         + " (I|II, II|III, III|IV; dotted lines in the figures); IV|V is not in its text, "
                         f"its Table 2 has {IV_V_BRACKET[0]:g} trapping and {IV_V_BRACKET[1]:g} passing.</p>")
        t3 = grp["table3"]
        if t3:
            rows3 = []
            for key in ("M_m", "M_m+M_b"):
                p = PAPER_TABLE_3[key] if paper_case else (None, None)
                rows3.append((key, t3[key]["f1"], p[0], t3[key]["f2"], p[1], t3[key]["sqrt_f1"]))
            parts.append("<h3>Table 3: cross-section factors</h3>" + _table(
                ("M", "f₁ (ours)", "f₁ (paper)", "f₂ (ours)", "f₂ (paper)", "√f₁"), rows3))
            parts.append(f"<p>Integration rule: {html.escape(results['integration_rule'])}</p>")
    parts.append("<h2>Figures</h2>")
    for caption, path in figures:
        parts.append(f"<figure><img src='{_png_data(path)}' alt='{html.escape(caption)}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("<h2>Run options</h2>" + _table(("option", "value"), sorted(base.items())))
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;color:#222}table{border-collapse:collapse;"
             "font-size:0.85em;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
             "img{max-width:100%}figure{margin:1.5em 0}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>protoimpact sweep</title><style>{style}</style>"
            f"</head><body>{''.join(parts)}</body></html>\n")
