"""The robot noise ablation's figure: success rate against the pose-estimate noise per task.

Drawn from ``noise_curve.json`` of a ``repro robot -m experiment=ablation_robot_noise`` sweep
(rates and Wilson 95 % intervals as the sweep computed them; nothing is recomputed here).
"""
from __future__ import annotations

from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style

__all__ = ["noise_curve_figure"]

_TASK_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")


def noise_curve_figure(curve: dict) -> Figure:
    """Per task: success rate vs position-noise sd (mm) with Wilson 95 % error bars; collapse line."""
    use_report_style()
    fig = new_figure(6.0, 3.2)
    ax = fig.subplots()
    tasks = list(curve["tasks"].items())
    width = 0.25 * min((b - a for a, b in zip(curve["levels_m"], curve["levels_m"][1:])), default=0.004) * 1e3
    for i, (task, t) in enumerate(tasks):
        # small horizontal offsets keep the error bars of the tasks apart at a shared level
        shift = (i - (len(tasks) - 1) / 2) * width / max(1, len(tasks) - 1) if len(tasks) > 1 else 0.0
        x = [1e3 * lv["sd_m"] + shift for lv in t["levels"]]
        y = [lv["success_rate"] for lv in t["levels"]]
        err = [[r - lv["ci_low"] for r, lv in zip(y, t["levels"])], [lv["ci_high"] - r for r, lv in zip(y, t["levels"])]]
        colour = _TASK_COLOURS[i % len(_TASK_COLOURS)]
        ax.errorbar(x, y, yerr=err, color=colour, marker="o", markersize=3.5, linewidth=1.2, capsize=2.5, label=task)
        if t["collapse_sd_m"] is not None:
            ax.axvline(1e3 * t["collapse_sd_m"] + shift, color=colour, linestyle=":", linewidth=0.9)
    ax.axhline(curve["collapse_rate"], color="#777777", linestyle="--", linewidth=0.8)
    ax.set_xticks([1e3 * sd for sd in curve["levels_m"]])
    ax.set_xlabel("position-noise sd of the object-pose estimate (mm, per axis)")
    ax.set_ylabel("task success rate")
    ax.set_ylim(-0.03, 1.03)
    ax.legend(frameon=False, loc="lower left")
    caption = (f"Success rate per task and noise level with Wilson 95 % intervals (noise_curve.json); dashed: "
               f"the collapse rate {curve['collapse_rate']}; dotted: where a task collapses.")
    return Figure("robot_noise_curve", "Robot success rate vs perception noise", caption, render_png(fig))
