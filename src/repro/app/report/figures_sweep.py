"""The report's figures of a sweep: one plot per ablation axis, from the jobs' metrics.

Nothing is fitted or measured here: each point is a group's statistic
(:mod:`repro.app.report.aggregate`, intervals from :mod:`repro.evaluation.stats`) or a seed's own value.
"""
from __future__ import annotations

from repro.app.report.aggregate import axis_value
from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style
from repro.app.report.palette import SERIES_PALETTE
from repro.app.run_index import HEADLINE_METRICS
from repro.evaluation.replicate_keys import parse_override

__all__ = ["axis_plot", "sweep_figures"]



def axis_plot(groups, axis: str, index: int) -> Figure:
    """One ablation axis: mean and 95 % interval over seeds of the headline metrics per value."""
    values = list(dict.fromkeys(axis_value(g, axis) for g in groups))
    # Groups that differ only in this axis form one series; other axes give other series.
    series: dict[str, list] = {}
    for g in groups:
        rest = " ".join(o for o in g.overrides if parse_override(o)[0] != axis and o not in g.common) or "(no other axis)"
        series.setdefault(rest, []).append(g)
    fig = new_figure(7.5, 2.4)
    axes = fig.subplots(1, len(HEADLINE_METRICS), squeeze=False)[0]
    n_series = len(series)
    for ax, (metric, label, _) in zip(axes, HEADLINE_METRICS):
        for s, (rest, members) in enumerate(series.items()):
            offset = (s - (n_series - 1) / 2) * 0.12
            for g in members:
                st = g.stat(metric)
                if st.mean is None:
                    continue
                x = values.index(axis_value(g, axis)) + offset
                seeds = g.values(metric)  # each seed's own value, beside the mean
                ax.plot([x + 0.06] * len(seeds), seeds, ".", color="#888888", markersize=3)
                if st.low is not None:
                    ax.errorbar(x, st.mean, yerr=[[st.mean - st.low], [st.high - st.mean]], fmt="o",
                                color=SERIES_PALETTE[s % len(SERIES_PALETTE)], capsize=3, markersize=4)
                else:
                    ax.plot(x, st.mean, "o", color=SERIES_PALETTE[s % len(SERIES_PALETTE)], markersize=4, fillstyle="none")
        ax.set_xticks(range(len(values)), values, rotation=30, ha="right")
        ax.set_title(label)
        ax.set_xlim(-0.5, len(values) - 0.5)
    if n_series > 1:
        handles = [axes[0].plot([], [], "o", color=SERIES_PALETTE[s % len(SERIES_PALETTE)])[0] for s in range(n_series)]
        fig.legend(handles, list(series), loc="outside lower center", ncol=min(3, n_series), frameon=False)
    fig.suptitle(f"ablation axis: {axis}")
    caption = (f"Mean over seeds of each group of jobs by the value of {axis} (filled: with 95 % interval "
               "over seeds, clipped to the score's range; open: a single seed, no interval); grey dots: "
               "the seeds' own values. Series: the other overrides of the group.")
    safe = "".join(ch if ch.isalnum() else "_" for ch in axis)
    return Figure(f"axis_{index:02d}_{safe}", f"Ablation axis {axis}", caption, render_png(fig))


def sweep_figures(groups, axes: list[str]) -> list[Figure]:
    """One :func:`axis_plot` per ablation axis of a sweep, in the order of ``axes``."""
    use_report_style()
    return [axis_plot(groups, axis, i) for i, axis in enumerate(axes)]
