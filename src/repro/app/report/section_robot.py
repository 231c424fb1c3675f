"""Section "Robot execution": the recognised gestures executed on the simulated Kinova Gen3.

For a run (results.json ``robot``, written by :mod:`repro.app.robot_stage`): per task the success
rate of the intended task with its Wilson 95 % interval (computed by the run with
:func:`repro.evaluation.stats.proportion_interval`), seconds per episode, the confusion between the
intended and the executed task, the command latency beside the paper's 0.33 s/frame, and one
filmstrip per task (inline JPEG) -- or, when the run had no offscreen renderer, the reason and
the numbers only. For a ``repro robot -m experiment=ablation_robot_noise`` sweep
(``noise_curve.json``): success rate against the pose-estimate noise per task, with intervals,
and where each task collapses. Every number is read from those files.
"""
from __future__ import annotations

import base64

from repro.app.report.cells import SECTION_TITLES, percent
from repro.app.report.document import Cell, FigureBlock, Paragraph, Section, Table, fmt, interval
from repro.app.report.load import RobotSweepData, RunData

__all__ = ["robot_section", "robot_figures", "noise_section", "PAPER_DETECTION_S_PER_FRAME"]

PAPER_DETECTION_S_PER_FRAME = 0.33
"""The paper's only timing figure (Sec. V-B: landmark detection per frame on a GT-710)."""


def robot_figures(run: RunData) -> list:
    """One figure per task's filmstrip (JPEG as the run stored it); [] without filmstrips."""
    from repro.app.report.figure_canvas import Figure

    strips = ((run.results.get("robot") or {}).get("filmstrips") or {}).get("strips") or {}
    out = []
    for task, s in strips.items():
        seconds = ", ".join(f"{t:.1f}" for t in s["frame_seconds"])
        out.append(Figure(
            name=f"robot_{task}", title=f"Filmstrip: {task}",
            caption=(f"{s['frames']} frames of one seeded {task} episode (seed {s['seed']}, camera {s['camera']}) at "
                     f"t = {seconds} s of simulated time; {s['steps']} control steps, "
                     f"{'succeeded' if s['success'] else 'failed'}. {s['bytes']:,} bytes."),
            png=base64.b64decode(s["image_base64"]), mime=s["mime"],
        ))
    return out


def _ms(stats: dict | None) -> str:
    return "-" if not stats else f"{1e3 * stats['median']:.2f} / {1e3 * stats['max']:.2f}"


def robot_section(run: RunData, figures: list) -> Section:
    """The section of a run; says so when the run did not execute the robot stage."""
    s = Section("robot", SECTION_TITLES["robot"])
    robot = run.results.get("robot")
    if not robot:
        return s.add(Paragraph("This run did not execute the robot stage (robot.enabled=false); "
                               "`repro run robot.enabled=true` or experiment=paper_tables adds it."))
    cfg = (run.config.get("robot") or {})
    sd = ((cfg.get("perception") or {}).get("position_sd"))
    b = robot["budget"]
    s.add(Paragraph(
        f"Each of {b['per_task']} test clips per gesture (chosen by the seed {b['seed']}, not by the outcome) was "
        f"executed as the task of its recognised gesture on a simulated Kinova Gen3 (robosuite 'Kinova3', scripted "
        f"skills; the arm is simulated, not the paper's physical arm) and scored on its intended task: a "
        f"misrecognised clip fails even if the robot did the wrong task well. The skills act on a noisy estimate "
        f"of the object pose (Gaussian, {fmt(1e3 * sd if sd is not None else None, 1)} mm sd per axis), not on the "
        f"simulator's exact pose. {b['episodes']} episodes, {b['seconds_total']:.1f} s in all when measured."))
    rows = []
    for task, t in robot["tasks"].items():
        rows.append([task, str(t["clips"]), f"{t['successes']}/{t['clips']}", percent(t["success_rate"]),
                     interval(t["ci_low"], t["ci_high"], 2), str(t["executed_successes"]),
                     fmt(t["steps_per_episode"], 0) if t["steps_per_episode"] is not None else "-",
                     fmt(t["seconds_per_episode"], 2)])
    m = robot["metrics"]
    rows.append([Cell("all", strong=True), str(m.get("task_success_videos", "")), "", percent(m.get("task_success_rate")),
                 interval(m.get("task_success_rate_ci_low"), m.get("task_success_rate_ci_high"), 2), "",
                 fmt(m.get("robot_steps_per_episode"), 0), fmt(m.get("robot_seconds_per_episode"), 2)])
    s.add(Table(["task (intended)", "clips", "succeeded", "rate", "Wilson 95 %", "executed task succeeded",
                 "steps / episode", "s / episode"], rows,
                caption="Success of the intended task per gesture (seconds: wall clock of reset + skill)."))
    conf = robot["confusion"]
    s.add(Table(["intended \\ executed", *conf["columns"]],
                [[label, *map(str, row)] for label, row in zip(conf["labels"], conf["counts"])],
                caption="Recognised (executed) task against the intended one ('none': no decision, nothing ran).",
                compact=True))
    lat = robot["latency"]
    det = run.results["metrics"].get("detection_time_s_per_frame")
    s.add(Table(["step", "median / max over the test clips (ms)"], [
        ["recognition: features + normalisation + GMM + vote", _ms(lat.get("recognition_seconds"))],
        ["task dispatch: skill lookup, pose estimate, first action", _ms(lat.get("dispatch_seconds"))],
        [Cell("end of clip -> first command to the arm", strong=True), _ms(lat.get("total_seconds"))],
        ["landmark detection per frame, paper (GT-710)", f"{1e3 * PAPER_DETECTION_S_PER_FRAME:.0f}"],
        ["landmark detection per frame, this run (MediaPipe)", "-" if det is None else f"{1e3 * det:.1f}"],
    ], caption=(f"Command latency, fastest of {lat['repeats']} per clip over {lat['clips']} clips"
                + ("" if lat.get("measured_in_this_run", True) else " (measured by the run that filled the cache)")
                + ". Detection runs per frame while the clip is recorded; the latency starts when the clip ends.")))
    strips = robot.get("filmstrips") or {}
    if strips.get("available"):
        for fig in figures:
            s.add(FigureBlock(fig))
    else:
        s.add(Paragraph(f"No filmstrips: {strips.get('reason') or 'not recorded by this run'}. Numbers only."))
    return s


def noise_section(data: RobotSweepData, figures: list) -> Section:
    """Success rate vs pose-estimate noise per task, with where each task collapses."""
    curve = data.curve
    s = Section("robot", f"{SECTION_TITLES['robot']}: success rate vs perception noise")
    levels = curve["levels_m"]
    s.add(Paragraph(
        f"A `repro robot` sweep over the sd of the object-pose estimate ({len(data.jobs)} jobs). Per task and "
        f"level: successful episodes, rate and Wilson 95 % interval. A task collapses at the smallest level whose "
        f"rate is below {curve['collapse_rate']}; 'certain' when the interval's upper bound is below it too. "
        "The arm is simulated; the noise is a modelled error, fixed per episode."))
    rows = []
    for task, t in curve["tasks"].items():
        by = {lv["sd_m"]: lv for lv in t["levels"]}
        cells = [task]
        for sd in levels:
            lv = by.get(sd)
            cells.append("-" if lv is None else
                         f"{lv['successes']}/{lv['episodes']} {interval(lv['ci_low'], lv['ci_high'], 2)}")
        c = t["collapse_sd_m"]
        cells.append(f"none up to {1e3 * max(by):g} mm" if c is None else
                     f"{1e3 * c:g} mm ({'certain' if t['collapse_certain'] else 'not certain'})")
        rows.append(cells)
    s.add(Table(["task", *[f"{1e3 * sd:g} mm" for sd in levels], "collapses at"], rows,
                caption="Successes / episodes [Wilson 95 %] per position-noise sd (per axis)."))
    for fig in figures:
        s.add(FigureBlock(fig))
    return s
