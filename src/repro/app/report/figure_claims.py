"""The strip plot of the first screen: every replicate seed's value of each measured claim.

One row per measured claim: a dot per seed, the 95 % interval of the mean as a bar, the mean as a
tick, and the paper's value (with its tolerance band for ``within`` claims, 0 for the paired
differences of ``greater`` claims) as a dashed line. Drawn from the verdict records in
results.json; nothing is computed here but the layout.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style

__all__ = ["claim_distributions"]


def _reference(claim: dict[str, Any]) -> tuple[float | None, float | None, str]:
    """(reference value, tolerance, label) drawn behind a claim's seeds."""
    rule = claim.get("rule")
    if rule == "greater":
        return 0.0, None, "0 (no difference)"
    if rule == "proportion":
        k, n = claim.get("paper_successes"), claim.get("paper_trials")
        if k and n:
            return k / n, None, f"paper {k}/{n}"
    if rule == "dominant_axes":
        return 0.0, None, "0 (no dominance)"
    value = claim.get("paper_value")
    if value is None:
        return None, None, ""
    tol = claim.get("tolerance") if rule == "within" else None
    return float(value), (float(tol) if tol else None), f"paper {value:g}"


def claim_distributions(claims: list[dict[str, Any]]):
    """The figure, or ``None`` when no claim has a replicate value."""
    rows = [c for c in claims if any(v is not None for v in (c.get("values") or []))]
    if not rows:
        return None
    use_report_style()
    fig = new_figure(7.0, 0.42 * len(rows) + 0.9)
    axes = fig.subplots(len(rows), 1, squeeze=False)[:, 0]
    rng = np.random.default_rng(0)  # jitter only: fixed so two builds give the same bytes
    for ax, c in zip(axes, rows):
        values = np.asarray([v for v in c["values"] if v is not None], dtype=float)
        ref, tol, label = _reference(c)
        if ref is not None and tol:
            ax.axvspan(ref - tol, ref + tol, color="#dddddd", zorder=0)
        if ref is not None:
            ax.axvline(ref, color="#555555", linestyle="--", linewidth=1, zorder=1)
        ax.scatter(values, rng.uniform(-0.25, 0.25, values.size), s=9, color="#1f77b4", alpha=0.7, zorder=2)
        low, high = (c.get("ci") or [None, None])[:2]
        if low is not None and high is not None:
            ax.plot([low, high], [0, 0], color="#d62728", linewidth=3, zorder=3, solid_capstyle="butt")
        if c.get("mean") is not None:
            ax.plot([c["mean"]], [0], marker="|", markersize=12, color="#d62728", zorder=4)
        what = "difference" if c.get("rule") == "greater" else ("margin" if c.get("rule") == "dominant_axes" else "")
        ax.set_yticks([])
        ax.set_ylim(-0.5, 0.5)
        ax.set_ylabel(f"{c['id']}\n{c['verdict']}" + (f" ({what})" if what else ""), rotation=0, ha="right",
                      va="center", fontsize=7)
        span = ([values.min(), values.max()] + ([ref - (tol or 0), ref + (tol or 0)] if ref is not None else [])
                + [v for v in (low, high) if v is not None])
        pad = 0.05 * (max(span) - min(span) or 1.0)
        ax.set_xlim(min(span) - pad, max(span) + pad)
        if label:
            ax.text(1.0, 0.98, label, transform=ax.transAxes, ha="right", va="top", fontsize=6, color="#555555")
    caption = ("Each dot is one replicate seed; red: mean and its 95 % t-interval; dashed: the paper's value "
               "(grey band: its tolerance) or 0 for paired differences and axis margins. From results.json claims.")
    return Figure("claim_distributions", "Measured claims over the replicate seeds", caption, render_png(fig))
