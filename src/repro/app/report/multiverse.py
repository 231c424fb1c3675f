"""Report section "Across plausible worlds": the verdicts of a multiverse (``multiverse.json``).

Reads the record :mod:`repro.app.multiverse` wrote into the multiverse's sweep directory; never
recomputes a statistic. Self-contained: :func:`summary_table` is the one-table summary (per
measured claim: robust verdict or world-dependent with its deciding knob, the share of accepted
worlds per verdict, the pooled predictive check of the paper's number) for a first screen, and
:func:`multiverse_section` the whole section (summary, how the worlds were built and
conditioned, a specification curve per claim, the worlds).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from repro.app.report.document import Cell, FigureBlock, Paragraph, Section, Table, fmt
from repro.app.report.load import ReportInputError
from repro.run.file_names import MULTIVERSE_FILE as MULTIVERSE_RECORD
from repro.multiverse.verdicts import TREE_DEPTH

__all__ = ["MULTIVERSE_RECORD", "MULTIVERSE_TITLE", "load_multiverse_record", "summary_table", "multiverse_section"]

MULTIVERSE_TITLE = "Across plausible worlds (multiverse)"
_VERDICT_COLOURS = {"consistent": "#2ca02c", "supported": "#2ca02c", "reproduced": "#2ca02c", "equivalent": "#17becf",
                    "inconsistent": "#d62728", "contradicted": "#d62728", "not reproduced": "#d62728",
                    "not robust": "#ff7f0e", "inconclusive": "#7f7f7f", "not applicable": "#bbbbbb"}


def load_multiverse_record(path: str | Path) -> dict[str, Any]:
    """``multiverse.json`` of a sweep directory (or the file itself); one line when unreadable."""
    p = Path(path)
    f = p / MULTIVERSE_RECORD if p.is_dir() else p
    try:
        record = json.loads(f.read_text())
    except (OSError, ValueError) as exc:
        raise ReportInputError(f"{f}: not a readable multiverse record ({exc})") from None
    for key in ("claims", "worlds", "counts", "design"):
        if key not in record:
            raise ReportInputError(f"{f}: field '{key}' missing (expected a multiverse.json of `repro multiverse`)")
    return record


def _measured(record: dict[str, Any]) -> list[dict[str, Any]]:
    return [c for c in record["claims"] if c.get("across_worlds")]


def shares_text(aw: dict[str, Any]) -> str:
    """``consistent 96%, inconclusive 4%``: the share of worlds per verdict, most frequent first."""
    shares = aw.get("shares", {})  # most frequent first, ties by name (a JSON copy may sort its keys)
    return ", ".join(f"{v} {shares[v]:.0%}" for v in sorted(shares, key=lambda v: (-shares[v], v))) or "-"


def _across(aw: dict[str, Any]) -> str:
    if aw.get("robust"):
        return f"robust ({aw['shares'][aw['verdict']]:.0%} of worlds): {aw['verdict']}"
    if aw.get("verdict") == "depends on the world":
        knob = aw.get("deciding_knob")
        split = aw.get("split")
        how = (f" ({split['knob']} <= {fmt(split['threshold'], 3)}: {split['below']}; above: {split['above']})"
               if split else "")
        acc = aw.get("tree_accuracy")
        fit = f"; the depth-{TREE_DEPTH} tree classifies {acc:.0%} of worlds" if acc is not None else ""
        return f"depends on the world: {knob or 'no single knob'}{how}{fit}"
    return aw.get("verdict", "-")


def _pooled(c: dict[str, Any]) -> str:
    p = c.get("pooled") or {}
    if not p:
        return "-"
    holm = p.get("verdict_holm")
    text = str(p.get("verdict"))
    if p.get("p_value") is not None:
        text += f" (p = {fmt(p['p_value'], 3)}"
        if holm is not None and p.get("p_holm") is not None:
            text += f"; Holm {fmt(p['p_holm'], 3)}: {holm}"
        text += ")"
    if p.get("share_at_margin") is not None:
        text += f"; one experiment shows the paper's margin or more with probability {p['share_at_margin']:.2f}"
    return text


def summary_table(record: dict[str, Any]) -> Table:
    """One row per measured claim: the multiverse's answer (first-screen summary)."""
    c = record["counts"]
    rows = []
    for claim in _measured(record):
        aw = claim["across_worlds"]
        robust = bool(aw.get("robust"))
        rows.append([Cell(claim["id"], code=True), claim.get("statement", ""),
                     Cell(_across(aw), strong=robust, cls="ok" if robust else "warn"), shares_text(aw), _pooled(claim)])
    return Table(
        ["claim", "statement", "across accepted worlds", "share of worlds per verdict",
         "pooled predictive check (one paper-sized experiment)"], rows,
        caption=(f"{c['accepted']} of {c['run']} worlds accepted by conditioning on Table III "
                 f"({c['rejected']} rejected, {c['screened_out']} screened out by realism, {c['failed']} failed); "
                 f"robust = one verdict in >= {record.get('robust_share', 0.9):.0%} of the accepted worlds; pooled = "
                 f"the claim's rule on the {c['pooled_replicates']} replicates of the accepted worlds (for a comparison "
                 "its signed-rank test is about the mean effect and sharpens with the pooled count; the probability "
                 "that one paper-sized experiment shows the paper's margin is the per-experiment reading)."))


def _spec_curve(record: dict[str, Any], claim: dict[str, Any]):
    from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style  # matplotlib: lazily

    use_report_style()
    knobs = record["knobs"]
    ranges = {k["name"]: (k["low"], k["high"]) for k in record["design"]["knobs"]}
    worlds = [w for w in record["worlds"] if w.get("accepted") and (w.get("effects") or {}).get(claim["id"], {}).get("mean") is not None]
    worlds.sort(key=lambda w: (w["effects"][claim["id"]]["mean"], w["index"]))
    fig = new_figure(7.5, 2.4 + 0.22 * len(knobs))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 0.22 * len(knobs) + 0.3]})
    x = np.arange(len(worlds))
    for i, w in enumerate(worlds):
        e = w["effects"][claim["id"]]
        colour = _VERDICT_COLOURS.get(w["verdicts"][claim["id"]], "#333333")
        top.plot([i, i], [e["low"], e["high"]], color=colour, lw=1.2, alpha=0.7)
        top.plot([i], [e["mean"]], "o", color=colour, ms=3.5)
    ref = claim.get("paper_value")
    if claim.get("rule") == "greater":
        top.axhline(0.0, color="#555555", lw=0.8)
        ref = claim.get("paper_margin")
    if ref is not None:
        top.axhline(float(ref), color="#d62728", lw=0.9, ls="--")
    from matplotlib.lines import Line2D

    seen = sorted({w["verdicts"][claim["id"]] for w in worlds})
    handles = [Line2D([], [], color=_VERDICT_COLOURS.get(v, "#333333"), marker="o", ms=4, lw=1.2, label=v)
               for v in seen]
    if ref is not None:
        handles.append(Line2D([], [], color="#d62728", ls="--", lw=0.9,
                              label="paper margin" if claim.get("rule") == "greater" else "paper"))
    top.legend(handles=handles, loc="best", frameon=False, fontsize=7)
    top.set_title(f"{claim['id']} per accepted world, sorted (mean, central 95 % of its replicates)", fontsize=8)
    top.xaxis.get_major_locator().set_params(integer=True)
    for r, k in enumerate(knobs):
        lo, hi = ranges.get(k, (0.0, 1.0))
        vals = [(w["knobs"][k] - lo) / (hi - lo) if hi > lo else 0.5 for w in worlds]
        bottom.scatter(x, np.full(len(x), r), c=vals, cmap="viridis", vmin=0, vmax=1, s=14, marker="s")
    bottom.set_yticks(range(len(knobs)), knobs)
    bottom.set_ylim(-0.5, len(knobs) - 0.5)
    bottom.set_xlabel("accepted world (sorted by the effect); knob colour: low (dark) to high (yellow) of its range")
    caption = (f"Specification curve of {claim['id']} over the {len(worlds)} accepted worlds: each world's mean with "
               "the central 95 % of one paper-sized experiment (its replicates), coloured by the world's own verdict; "
               "below, each world's knob values within their ranges. Dashed: the paper's value (a comparison: its "
               "margin; solid: no difference).")
    return Figure(f"multiverse_{claim['id']}", f"Specification curve: {claim['id']}", caption, render_png(fig))


def _worlds_table(record: dict[str, Any]) -> Table:
    knobs = record["knobs"]
    rows = []
    for w in record["worlds"]:
        cond = w.get("conditioning") or {}
        status = w["status"] if w["status"] != "run" else ("accepted" if w.get("accepted") else "rejected")
        rows.append([str(w["index"]), *[fmt(w["knobs"][k], 3) for k in knobs], status,
                     fmt(cond.get("p_value"), 3) if cond else "-",
                     fmt((w.get("screen") or {}).get("distance"), 3) if w.get("screen") else "-"])
    return Table(["world", *knobs, "status", "conditioning p", "realism distance"], rows, compact=True,
                 caption="Every world of the design: its knob values, whether it was run and accepted, the "
                         "conditioning p-value (accepted when > alpha) and its realism distance to the real hands.")


def multiverse_section(record: dict[str, Any], *, one_world_below: bool = False) -> tuple[Section, list]:
    """The section and its figures; ``one_world_below``: the report's other sections are one run's
    (one world), and the section says so."""
    s = Section("multiverse", MULTIVERSE_TITLE)
    c, d = record["counts"], record["design"]
    cond = record["conditioning"]
    s.add(Paragraph(
        f"The verdicts of this reproduction are about the paper, not one synthetic world: {c['worlds']} worlds "
        f"({d['method']} design, seed {d['seed']}) over {len(d['knobs'])} generator knobs the paper does not fix, "
        f"each run with the paper's protocol for {d['n_seeds']} replicate seeds (from {d['first_seed']}). Worlds are "
        f"conditioned on the paper's Table III ({', '.join(f'{m} = {v}' for m, v in zip(cond['metrics'], cond['paper_values']))}): "
        f"{c['accepted']} of {c['run']} accepted.", cls="lead"))
    s.add(summary_table(record))
    if one_world_below:
        s.add(Paragraph("The sections after this one are ONE world -- this run's own data preset -- with its "
                        "seed-only intervals: their verdicts are that world's, not the reproduction's; the table "
                        "above is.", cls="small"))
    scr = record.get("screening") or {}
    if scr.get("status") == "screened":
        screen_text = (f"Realism screening: each world's realism distance to {scr['real']['clips']} real hand sequences "
                       f"(sum over {', '.join(scr['statistics'])} of Wasserstein / real 10-90 % spread, "
                       f"{scr['videos_per_gesture']} clips per gesture, seed {scr['seed']}); threshold "
                       f"{fmt(scr['max_distance'], 3)} (the generator's defaults: {fmt(scr['default_distance'], 3)}); "
                       f"{c['screened_out']} world(s) screened out, listed below and not used.")
    else:
        screen_text = f"No realism screening: {scr.get('reason', 'not configured')}."
    cost = record.get("cost") or {}
    s.add(Paragraph("How: " + record.get("rule", "")), Paragraph(screen_text, cls="small"))
    s.add(Paragraph(f"Cost: {fmt(cost.get('seconds_per_world_cell_median'), 2)} s per world-cell (one world, one "
                    f"seed; median over {cost.get('cells_timed', 0)} computed worlds); sweep wall time "
                    f"{'-' if cost.get('sweep_wall_s') is None else round(cost['sweep_wall_s'])} s.", cls="small"))
    knob_rows = [[Cell(k["name"], code=True), Cell(k["target"], code=True),
                  f"{k['low']:g} .. {k['high']:g}" + (" (integer)" if k.get("integer") else "")
                  + (" (x default)" if k.get("scale") else ""), k.get("why", "")] for k in d["knobs"]]
    s.add(Table(["knob", "data.synth target", "range", "why the paper leaves it open"], knob_rows,
                caption="The knobs of the multiverse (conf/multiverse/" + record["name"] + ".yaml)."))
    figures = []
    for claim in _measured(record):
        if any((w.get("effects") or {}).get(claim["id"], {}).get("mean") is not None
               for w in record["worlds"] if w.get("accepted")):
            fig = _spec_curve(record, claim)
            figures.append(fig)
            s.add(FigureBlock(fig))
    s.add(_worlds_table(record))
    return s, figures
