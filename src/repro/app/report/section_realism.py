"""Report section "How real is the synthetic hand?": synthetic vs real hands' realism statistics.

Reads the run's ``realism.json`` (:mod:`repro.realism.evidence`, saved by runs on
``data=realistic`` and by ``repro calibrate target=realism``); never recomputes a statistic.
Shows, per statistic, the distributions of the uncalibrated generator, the realism-calibrated
one and the real clips side by side, with each synthetic set's two-sample distances to the
real one (Wasserstein-1 and Kolmogorov-Smirnov, :func:`repro.evaluation.stats.two_sample_distance`).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from repro.app.report.document import FigureBlock, Paragraph, Section, Table, fmt

__all__ = ["REALISM_TITLE", "realism_section"]

REALISM_TITLE = "How real is the synthetic hand?"
_SET_LABELS = {"uncalibrated": "synthetic, uncalibrated", "calibrated": "synthetic, realism-calibrated",
               "real": "real (fingerspelling lexicon)"}
_SET_COLOURS = {"uncalibrated": "#999999", "calibrated": "#1f77b4", "real": "#d62728"}


def _quantiles(s: dict[str, Any] | None) -> str:
    if not s or not s.get("n"):
        return "-"
    return f"{fmt(s['median'], 3)} [{fmt(s['q10'], 3)}, {fmt(s['q90'], 3)}] (n {s['n']})"


def _table(ev: dict[str, Any]) -> Table:
    has_real = "real" in ev["summary"]
    rows = []
    for stat in ev["statistics"]:
        row = [stat, "matched" if stat in ev["matched"] else "reported"]
        row.append(_quantiles(ev["summary"].get("real", {}).get(stat)) if has_real else "not fetched")
        for name in ("uncalibrated", "calibrated"):
            row.append(_quantiles(ev["summary"][name][stat]))
            d = ev["distances"].get(name, {}).get(stat)
            row.append("-" if not d else f"{fmt(d.get('distance', d['wasserstein']), 3)} / {fmt(d['ks'], 3)}")
        closer = ev.get("closer", {}).get(stat)
        row.append("-" if closer is None else "yes" if closer else "no")
        rows.append(row)
    space = ev.get("space", "metric camera x-y")
    rate = (f"re-timed like the real clips (factors {fmt(min(ev['time_factors']), 3)}-{fmt(max(ev['time_factors']), 3)})"
            if ev.get("time_factors") else "at the generator's native rate")
    return Table(
        ["statistic", "calibration", "real: median [q10, q90]", "uncalibrated", "d / KS to real",
         "realism-calibrated", "d / KS to real", "calibrated nearer?"], rows,
        caption="Realism statistics (x and y only, in hand sizes; repro.realism.statistics; per sequence, the ratio "
                "spreads per gesture or letter): median and 10-90 % range of each set, each synthetic set's "
                "Wasserstein-1 / Kolmogorov-Smirnov distance to the real clips (repro.evaluation.stats.two_sample_distance), "
                f"and whether the calibrated set is nearer than the uncalibrated. Synthetic sets in {space}, {rate}.")


def _figure(ev: dict[str, Any]):
    from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style  # matplotlib: lazily

    use_report_style()
    stats = ev["statistics"]
    sets = [s for s in ("uncalibrated", "calibrated", "real") if s in ev["values"]]
    cols = 4
    rows = int(np.ceil(len(stats) / cols))
    fig = new_figure(7.5, 1.7 * rows + 0.5)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, stat in zip(axes, stats):
        data = [np.array([v for v in ev["values"][s][stat] if v is not None], dtype=float) for s in sets]
        keep = [(s, d) for s, d in zip(sets, data) if d.size]
        if keep:
            parts = ax.violinplot([d for _, d in keep], showmedians=True, showextrema=False)
            for body, (s, _) in zip(parts["bodies"], keep):
                body.set_facecolor(_SET_COLOURS[s])
                body.set_alpha(0.5)
            ax.set_xticks(range(1, len(keep) + 1), [s[:5] for s, _ in keep])
        ax.set_title(stat + (" *" if stat in ev["matched"] else ""))
    for ax in axes[len(stats):]:
        ax.set_axis_off()
    fig.suptitle("Realism statistics per sequence: uncalibrated / realism-calibrated synthetic / real "
                 "(* matched by the calibration)")
    caption = (f"Violin plots of each statistic over the sequences of each set: synthetic sets of "
               f"{ev['videos_per_gesture']} clips per gesture of {ev['gestures']} on seed(s) {_seeds(ev)}; "
               + (f"real: {ev['real'].get('clips')} clips of {ev['real'].get('languages')} sign languages."
                  if "real" in ev["values"] else "real hands not fetched."))
    return Figure("realism", "How real is the synthetic hand?", caption, render_png(fig))


def realism_section(run) -> tuple[Section, list]:
    """The section and its figures (empty when the run saved no evidence)."""
    s = Section("realism", REALISM_TITLE)
    ev = run.realism
    if ev is None:
        s.add(Paragraph(
            "This run saved no realism evidence (realism.json): runs on the realism-calibrated preset "
            "(data=realistic, data.realism_evidence=true) and `repro calibrate target=realism` write it."))
        return s, []
    if "real" not in ev["values"]:
        s.add(Paragraph("The real hand data were not fetched when this run was made ("
                        + str(ev["real"].get("missing", "")) + "), so only the two synthetic sets are shown "
                        "and no distance to real hands is measured.", cls="lead"))
    else:
        obj = ev["objective"]
        s.add(Paragraph(
            f"The generator's hands against {ev['real']['clips']} real MediaPipe hand sequences "
            f"({ev['real']['languages']} sign languages, fingerspelling): the realism calibration matched "
            f"{', '.join(ev['matched'])} (never a silhouette or an accuracy). Its objective, the sum of "
            f"distances (W1; for the missing rate the difference of the rates within clips that show the hand) "
            f"over the matched statistics each divided by the real 10-90 % spread, is "
            f"{fmt(obj['uncalibrated'], 3)} for the uncalibrated generator and {fmt(obj['calibrated'], 3)} "
            f"for the calibrated one on fresh seed(s) {_seeds(ev)}.", cls="lead"))
        if ev["real"].get("note"):
            s.add(Paragraph("Caveat: " + ev["real"]["note"] + ".", cls="small"))
    s.add(_table(ev))
    figure = _figure(ev)
    s.add(FigureBlock(figure))
    return s, [figure]


def _seeds(ev: dict[str, Any]) -> str:
    seeds = ev.get("seeds") or [ev["seed"]]
    return f"{seeds[0]}-{seeds[-1]} (pooled)" if len(seeds) > 1 else str(seeds[0])
