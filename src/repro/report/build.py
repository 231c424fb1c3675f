"""``repro report``: a run or sweep directory -> ``index.html`` + ``report.md`` + ``figures/``.

The content is built once as a :mod:`~repro.report.document` (sections of tables, paragraphs,
figures) and rendered by two jinja2 templates. Every number comes from the run's files; the
sentences of the reviewer notes are chosen from those numbers (e.g. "the same prediction for
208 of 208 clips"), not written by hand. Two builds of the same inputs give the same bytes
except for the build timestamp (``SOURCE_DATE_EPOCH`` pins it).

Sections, in order: Summary, The paper's tables, Figures, Reviewer notes, Provenance.
"""
from __future__ import annotations

import base64
import datetime as _dt
import gzip
import os
import shlex
import shutil
from pathlib import Path

from repro import __version__
from repro.manifest import RESULTS_FILE
from repro.report.document import Cell, Code, FigureBlock, Paragraph, Section, Table, fmt, interval
from repro.report.load import Reader, ReportInputError, RunData, SweepData, load
from repro.stats import mean_interval

__all__ = ["SECTION_TITLES", "build_report", "default_out_dir", "TIMESTAMP_PATTERNS"]

SECTION_TITLES = {
    "summary": "Summary: the paper's claims",
    "tables": "The paper's tables, re-made",
    "figures": "Figures",
    "notes": "Reviewer notes (computed by the run)",
    "provenance": "Provenance",
}

TIMESTAMP_PATTERNS = (r'<time class="built" datetime="[^"]*">[^<]*</time>', r"Built at [0-9T:\-+Z ]+ by")
"""Regular expressions of the only parts of a report that differ between two builds."""

_SNAPSHOT_MARK = ".repro-snapshot"
_GZIP_ABOVE = 64 * 1024  # snapshot CSVs larger than this are stored gzip-compressed

_VERDICT_CLASS = {"reproduced": "ok", "not reproduced": "bad", "not applicable": "na"}


# --------------------------------------------------------------------------- helpers


def _verdict_cell(verdict: str) -> Cell:
    cls = _VERDICT_CLASS.get(verdict, "mixed" if verdict.startswith("mixed") else None)
    return Cell(verdict, cls=cls, strong=True)


def _paper(claim: dict) -> str:
    v = claim.get("paper_value")
    # Counts (80 videos, 150 frames) come from YAML as floats; show them as the integers they are.
    value = fmt(int(v) if claim.get("rule") == "equals" and isinstance(v, float) and v.is_integer() else v)
    iv = claim.get("paper_interval")
    if iv:
        value += " " + interval(*iv)
    if claim.get("rule") == "within" and claim.get("tolerance") is not None:
        value += f" (tol. {fmt(claim['tolerance'], 3)})"
    return value


def _reproduced(claim: dict) -> str:
    value = fmt(claim.get("reproduced"))
    iv = claim.get("reproduced_interval")
    if iv:
        value += " " + interval(*iv)
    return value


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _metric(run: RunData, key: str):
    return run.results["metrics"].get(key)


def _acc(run: RunData, prefix: str, split: str) -> str:
    m = run.results["metrics"]
    a = m.get(f"{prefix}accuracy_{split}")
    if a is None:
        return "-"
    return f"{fmt(a, 3)} {interval(m.get(f'{prefix}accuracy_{split}_ci_low'), m.get(f'{prefix}accuracy_{split}_ci_high'))}".strip()


def _undefined(run: RunData, key: str) -> str:
    return run.results.get("undefined", {}).get(key, "")


# --------------------------------------------------------------------------- 1. summary


def _claims_table(claims: list[dict]) -> Table:
    rows = []
    for c in claims:
        rows.append([
            Cell(c["id"], code=True),
            f"{c['statement']} ({c['source']})",
            _paper(c),
            _reproduced(c),
            _verdict_cell(c["verdict"]),
            c.get("status", ""),
            c.get("reason", ""),
        ])
    return Table(["claim", "statement (where)", "paper", "reproduced [95 % interval]", "verdict", "status", "why"], rows)


def _verdict_counts(verdicts: list[str]) -> str:
    from collections import Counter

    counts = Counter(verdicts)
    order = ["reproduced", "not reproduced", "not applicable"]
    parts = [f"{counts[k]} {k}" for k in order if counts[k]] + [f"{n} {k}" for k, n in sorted(counts.items()) if k not in order]
    return ", ".join(parts)


_HOW_TO_READ = (
    "How to read the verdicts: 'reproduced' means the rule in conf/paper/claims.yaml holds for this "
    "run (within: |reproduced - paper| <= tolerance; greater: the proposed model beats the baseline; "
    "interval_overlap: the 95 % intervals overlap; equals / at_most: as named). 'not applicable' means "
    "the metric was not measured here, with the reason. Status 'calibrated' marks a claim whose metric "
    "was used to tune the synthetic data, so agreement there is by construction; 'out-of-sample' claims "
    "were not used for tuning. The tolerances are the project's judgement, not the paper's: the paper "
    "reports no spread."
)


def _summary_run(run: RunData) -> Section:
    s = Section("summary", SECTION_TITLES["summary"])
    claims = run.results["claims"]
    s.add(Paragraph(f"{len(claims)} claims of the paper checked against run '{run.name}': "
                    f"{_verdict_counts([c['verdict'] for c in claims])}.", cls="lead"))
    s.add(_claims_table(claims), Paragraph(_HOW_TO_READ, cls="small"))
    return s


def _stat_text(st) -> str:
    """``mean [low, high] (n=3)``; a value equal in every seed (a count) once, without interval."""
    if st.mean is None:
        return "- (n=0)"
    if st.std == 0:
        v = st.mean
        return f"{fmt(int(v) if float(v).is_integer() else v)} (all {st.n} seeds)"
    return f"{fmt(st.mean)} {interval(st.low, st.high)} (n={st.n})".replace("  ", " ")


def _group_claims_table(group) -> Table:
    """Claims of one sweep group: mean [95 % interval over seeds] and the verdict of every seed."""
    runs = [j.run for j in group.completed]
    rows = []
    for i, claim in enumerate(runs[0].results["claims"]):
        per_seed = [r.results["claims"][i] for r in runs if i < len(r.results["claims"])]
        verdicts = [c["verdict"] for c in per_seed]
        st = group.stat(claim["metric"])
        reproduced = _stat_text(st)
        distinct = sorted(set(verdicts))
        if len(distinct) == 1:
            verdict = f"{distinct[0]} ({len(verdicts)}/{len(verdicts)})" if len(verdicts) > 1 else distinct[0]
            vcell = Cell(verdict, cls=_VERDICT_CLASS.get(distinct[0]), strong=True)
        else:
            k = verdicts.count("reproduced")
            vcell = Cell(f"mixed: reproduced in {k}/{len(verdicts)}", cls="mixed", strong=True)
        statuses = sorted({c.get("status", "") for c in per_seed})
        rows.append([Cell(claim["id"], code=True), f"{claim['statement']} ({claim['source']})", _paper(claim),
                     reproduced, vcell, " / ".join(statuses), "; ".join(dict.fromkeys(c["reason"] for c in per_seed[:1]))])
    return Table(["claim", "statement (where)", "paper", "reproduced: mean [95 % t-interval over seeds]", "verdict (seeds)",
                  "status", "why (first seed)"], rows, caption=f"group {group.label}: {len(group.jobs)} job(s), {len(runs)} completed")


def _jobs_table(sweep: SweepData) -> Table:
    rows = []
    for job in sweep.jobs:
        cls = "ok" if job.run is not None else "bad"
        rows.append([Cell(job.name, code=True), Cell(" ".join(job.overrides), code=True), Cell(job.status, cls=cls),
                     job.reason or ""])
    return Table(["job", "overrides", "status", "note"], rows, caption="jobs of the sweep")


def _summary_sweep(sweep: SweepData, groups, source: str) -> Section:
    s = Section("summary", SECTION_TITLES["summary"])
    n_ok = len(sweep.completed)
    s.add(Paragraph(f"Sweep '{sweep.name}': {len(sweep.jobs)} job(s), {n_ok} completed, in {len(groups)} group(s) "
                    f"of overrides other than seeds. Means and 95 % intervals over seeds are {source}.", cls="lead"))
    if groups and groups[0].common:
        s.add(Paragraph("Overrides common to every job: " + " ".join(groups[0].common), cls="small"))
    for g in groups:
        if g.completed:
            s.add(_group_claims_table(g))
        else:
            s.add(Paragraph(f"group {g.label}: no completed job, no verdicts."))
    s.add(_jobs_table(sweep), Paragraph(_HOW_TO_READ, cls="small"))
    return s


# --------------------------------------------------------------------------- 2. tables


def _table2(run: RunData) -> Section:
    s = Section("table2", "Table II analogue: landmark votes of test videos", grid=True)
    table2 = run.results.get("table2") or []
    classes = run.results["classes"]
    if not table2:
        s.add(Paragraph("No test videos in this run, so no Table II."))
        return s
    s.add(Paragraph("As in the paper's Table II: for a few test videos, each landmark's probability of "
                    "belonging to each gesture (the summed responsibility of the components mapped to it) "
                    "and its vote (most responsible component's gesture); the video takes the majority."))
    for video in table2:
        rows = []
        for lm in video["landmarks"]:
            rows.append([lm["landmark"]] + [f"{lm['p'][c]:.3f}" for c in classes]
                        + [Cell(lm["vote"] or "-", strong=lm["vote"] == video["predicted"])])
        rows.append([Cell("votes", strong=True)] + [Cell(str(video["votes"][c]), strong=True) for c in classes]
                    + [Cell(video["predicted"], strong=True, cls="ok" if video["predicted"] == video["gesture"] else "bad")])
        caption = f"{video['video_id']}: true {video['gesture']}, predicted {video['predicted']}"
        s.add(Table(["landmark"] + [f"p({c})" for c in classes] + ["vote"], rows, caption=caption, compact=True))
    return s


def _silhouette_table(run: RunData, split: str, paper: dict[str, float | None]) -> Table:
    m = run.results["metrics"]
    rows = []
    for name, prefix, acc_prefix in (("proposed (GMM + landmark vote)", "", ""),
                                     ("baseline (Maharani 2018: K-means; SVM accuracy)", "baseline_", "baseline_")):
        value = m.get(f"{prefix}silhouette_{split}")
        p = paper.get(prefix)
        diff = None if value is None or p is None else abs(value - p)
        rows.append([name, fmt(p), fmt(value) if value is not None else f"- ({_undefined(run, f'{prefix}silhouette_{split}')})",
                     fmt(diff), fmt(m.get(f"{prefix}ari_{split}")), fmt(m.get(f"{prefix}nmi_{split}")),
                     _acc(run, acc_prefix, split)])
    rows.append(["baseline K-means clusters, voted like the GMM", "-", "-", "-", "-", "-", _acc(run, "baseline_kmeans_", split)])
    rows.append(["supervised reference (same features)", "-", "-", "-", "-", "-", _acc(run, "reference_", split)])
    return Table(["method", "paper silhouette", "reproduced silhouette", "|difference|", "ARI", "NMI",
                  "accuracy [95 % Wilson]"], rows)


def _paper_values(run: RunData, split: str) -> dict[str, float | None]:
    out: dict[str, float | None] = {"": None, "baseline_": None}
    for c in run.results["claims"]:
        if c["metric"] == f"silhouette_{split}" and c.get("paper_value") is not None:
            out[""] = c["paper_value"]
        if c["metric"] == f"baseline_silhouette_{split}" and c.get("paper_value") is not None:
            out["baseline_"] = c["paper_value"]
    return out


def _timing_paragraph(run: RunData) -> Paragraph:
    m = run.results["metrics"]
    det = m.get("detection_time_s_per_frame")
    paper = next((c.get("paper_value") for c in run.results["claims"] if c["metric"] == "detection_time_s_per_frame"), None)
    rec = m.get("recognition_time_s_per_frame")
    claim = next((c for c in run.results["claims"] if c["metric"] == "detection_time_s_per_frame"), None)
    why = _undefined(run, "detection_time_s_per_frame") or (claim or {}).get("reason") or "not measured in this run"
    det_text = f"{fmt(det)} s per frame" if det is not None else why
    return Paragraph(f"Detection time: paper {fmt(paper)} s per frame (landmark detection on a GeForce GT-710); "
                     f"this run: {det_text}. Recognition from landmarks (features, normalisation, vote; fastest "
                     f"of repeated timings on this machine's CPU): {fmt(rec)} s per frame.")


def _realtime_table(run: RunData) -> Table:
    m = run.results["metrics"]
    notes = run.results.get("reviewer_notes") or {}
    paper = notes.get("paper_realtime")
    claim = next((c for c in run.results["claims"] if c["metric"] == "accuracy_people"), None)
    rows = []
    if paper:
        rows.append(["paper (Sec. V-B): 48 of 50 persons", f"{paper['correct']}/{paper['n']}", fmt(paper["accuracy"], 3),
                     interval(paper["ci_low"], paper["ci_high"])])
    elif claim and claim.get("paper_interval"):
        rows.append(["paper (Sec. V-B)", "-", fmt(claim.get("paper_value"), 3), interval(*claim["paper_interval"])])
    for name, prefix, split in (("this run, proposed, people split", "", "people"),
                                ("this run, proposed, test split", "", "test"),
                                ("this run, baseline SVM, people split", "baseline_", "people"),
                                ("this run, baseline K-means vote, people split", "baseline_kmeans_", "people"),
                                ("this run, supervised reference, people split", "reference_", "people")):
        a = m.get(f"{prefix}accuracy_{split}")
        if a is None:
            continue
        correct = m.get(f"{prefix}accuracy_{split}_correct")
        n = m.get(f"n_{split}_videos")
        counts = f"{correct}/{n}" if correct is not None else f"n={n}"
        rows.append([name, counts, fmt(a, 3), interval(m.get(f"{prefix}accuracy_{split}_ci_low"),
                                                       m.get(f"{prefix}accuracy_{split}_ci_high"))])
    persons = m.get("n_people_persons")
    return Table(["source", "correct / n", "accuracy", "95 % Wilson interval"], rows,
                 caption=f"real-time test: the 'people' split has {fmt(persons)} persons")


def _tables_run(run: RunData, title_suffix: str = "") -> list[Section]:
    out = [_table2(run)]
    t3 = Section("table3", "Table III: training silhouette, proposed vs baseline" + title_suffix)
    t3.add(_silhouette_table(run, "train", _paper_values(run, "train")))
    t4 = Section("table4", "Table IV: testing silhouette, proposed vs baseline" + title_suffix)
    t4.add(_silhouette_table(run, "test", _paper_values(run, "test")), _timing_paragraph(run))
    rt = Section("realtime", "Real-time accuracy" + title_suffix)
    rt.add(_realtime_table(run))
    return out + [t3, t4, rt]


def _tables_section_run(run: RunData) -> Section:
    s = Section("tables", SECTION_TITLES["tables"])
    s.subsections = _tables_run(run)
    return s


_GROUP_METRICS = (
    ("silhouette_train", "silhouette train"), ("baseline_silhouette_train", "baseline silhouette train"),
    ("silhouette_test", "silhouette test"), ("baseline_silhouette_test", "baseline silhouette test"),
    ("accuracy_test", "accuracy test"), ("accuracy_people", "accuracy people"),
)


def _tables_section_sweep(sweep: SweepData, groups, rep: RunData | None) -> Section:
    s = Section("tables", SECTION_TITLES["tables"])
    g = s.sub("groups", "Tables III/IV and real-time accuracy by group: mean [95 % interval over seeds]")
    rows = []
    for group in groups:
        row = [Cell(group.label, code=True), str(len(group.completed))]
        for metric, _ in _GROUP_METRICS:
            row.append(_stat_text(group.stat(metric)))
        rows.append(row)
    g.add(Table(["group", "seeds"] + [label for _, label in _GROUP_METRICS], rows))
    if rep is not None:
        s.subsections += _tables_run(rep, f" (representative job {rep.name})")
    return s


# --------------------------------------------------------------------------- 3. figures


def _figures_section(run_figs, sweep_figs=(), rep_name: str | None = None) -> Section:
    s = Section("figures", SECTION_TITLES["figures"])
    for fig in sweep_figs:
        s.add(FigureBlock(fig))
    if rep_name and run_figs:
        s.add(Paragraph(f"The figures below are of the representative job {rep_name}."))
    for fig in run_figs:
        s.add(FigureBlock(fig))
    if not run_figs and not sweep_figs:
        s.add(Paragraph("No figure could be drawn: the run directory has no features.csv, model.json or silhouette_samples.csv."))
    return s


# --------------------------------------------------------------------------- 4. notes


def _note_time_order(notes: dict) -> Section:
    s = Section("note-time-order", "(a) The variance feature ignores time order")
    t = notes.get("time_order")
    if not t:
        return s.add(Paragraph("Not computed in this run."))
    rows, sentences = [], []
    for kind, entry in t["features"].items():
        if "error" in entry:
            sentences.append(f"The {kind} feature could not be fitted for comparison: {entry['error']}")
            continue
        total = same = 0
        for split, sp in entry["splits"].items():
            if sp is None:
                continue
            total += sp["n_clips"]
            same += sp["same_prediction"]
            rows.append([kind + (" (this run)" if entry["from_run_model"] else " (refitted)"), split, str(sp["n_clips"]),
                         f"{sp['same_prediction']} ({_pct(sp['agreement'])})",
                         f"{fmt(sp['accuracy_original'], 3)} -> {fmt(sp['accuracy_reversed'], 3)}",
                         fmt(sp["max_abs_feature_change"])])
        change = entry["max_abs_feature_change"]
        if total == 0:
            continue
        sentence = (f"{kind}: {same} of {total} held-out clips kept their prediction when played backwards; "
                    f"the features changed by at most {fmt(change)} (normalised units)")
        if same == total and change < 1e-9:
            sentence += " -- rounding only: the feature cannot tell a gesture from its time-reversal."
        elif same < total:
            sentence += f" -- the feature depends on time order ({total - same} prediction(s) changed)."
        else:
            sentence += " -- the features depend on time order, although no prediction changed on these clips."
        sentences.append(sentence)
    s.add(Paragraph("Each held-out clip is reversed in time, its features recomputed and classified by the "
                    "same fitted model (for the feature kind not used by the run, a model refitted on the "
                    "same landmarks)."))
    for sentence in sentences:
        s.add(Paragraph(sentence, cls="finding"))
    s.add(Table(["feature", "split", "clips", "same prediction", "accuracy original -> reversed",
                 "max |feature change|"], rows))
    return s


def _note_silhouette(run: RunData, notes: dict) -> Section:
    s = Section("note-silhouette", "(b) What the silhouette score measures")
    sil = notes.get("silhouette")
    if not sil:
        return s.add(Paragraph("Not computed in this run."))
    m = run.results["metrics"]
    rows = []
    for split, e in sil["splits"].items():
        if e is None:
            continue
        rows.append([split, str(e["n_points"]), str(e["n_videos"]), fmt(e["silhouette_model_labels"]),
                     fmt(e["silhouette_true_labels"]), fmt(e["silhouette_video_level"]), fmt(e["ari"]), fmt(e["nmi"]),
                     fmt(e["accuracy"], 3), _pct(e["between_video_share"])])
    s.add(Paragraph("The paper's silhouette labels every point by the model's own most responsible "
                    "component, and counts each of a video's landmarks as a separate point. Beside it: the "
                    "silhouette under the true gestures, a video-level silhouette (one 21 x d vector per "
                    "video, labelled by its voted gesture), agreement with the gestures (ARI, NMI, "
                    "accuracy), and the share of the per-sample silhouette variance that lies between videos."))
    for split in ("train", "test"):
        e = sil["splits"].get(split)
        if not e:
            continue
        base_sil, base_ari = m.get(f"baseline_silhouette_{split}"), m.get(f"baseline_ari_{split}")
        own_sil, own_ari = e["silhouette_model_labels"], e["ari"]
        if None not in (base_sil, base_ari, own_sil, own_ari):
            by_sil = "above" if own_sil > base_sil else "below"
            by_ari = "above" if own_ari > base_ari else "below"
            agree = "agree" if by_sil == by_ari else "disagree"
            s.add(Paragraph(f"{split}: the silhouette ranks the proposed model {by_sil} the baseline "
                            f"({fmt(own_sil)} vs {fmt(base_sil)}), ARI against the gestures ranks it {by_ari} "
                            f"({fmt(own_ari)} vs {fmt(base_ari)}): the two measures {agree}.", cls="finding"))
        share = e["between_video_share"]
        if share is not None and sil["n_voters_per_video"] > 1:
            tail = (f"the {e['n_points']} points behave more like {e['n_videos']} observations than {e['n_points']}"
                    if share > 0.5 else "the landmarks of a video vary fairly independently")
            s.add(Paragraph(f"{split}: {_pct(share)} of the variance of the per-sample silhouette values lies "
                            f"between videos: {tail}.", cls="finding"))
    if sil["n_voters_per_video"] == 1:
        s.add(Paragraph("This run fits one point per video (model.granularity=videos), so the independence "
                        "caveat does not apply.", cls="finding"))
    s.add(Table(["split", "points", "videos", "silhouette (model labels)", "silhouette (true gestures)",
                 "video-level silhouette", "ARI", "NMI", "accuracy", "between-video share"], rows))
    return s


def _note_mapping(notes: dict) -> Section:
    s = Section("note-mapping", "(c) The component-to-gesture mapping")
    mp = notes.get("mapping")
    if not mp:
        return s.add(Paragraph("Not computed in this run."))
    s.add(Paragraph(f"The GMM is fitted without labels, but its components become gestures through the "
                    f"'{mp['rule']}' mapping of the component x gesture contingency table of the training "
                    f"points, which uses the training labels (the paper does not say how it maps them)."))
    classes = mp["classes"]
    one = ("one-to-one: every gesture has exactly one component" if mp["one_to_one"] else
           "not one-to-one" + (f"; gestures without a component: {', '.join(mp['gestures_without_component'])}"
                               if mp["gestures_without_component"] else ""))
    s.add(Paragraph(f"The mapping is {one}. {mp['train_points_agreeing']} of {mp['train_points']} training points "
                    f"({_pct(mp['agreement'])}) lie in a component mapped to their own gesture.", cls="finding"))
    alt = mp["alternative"]
    if alt["same_as_used"]:
        s.add(Paragraph(f"The '{alt['rule']}' rule gives the same mapping.", cls="finding"))
    else:
        accs = ", ".join(f"{k} accuracy {fmt(v, 3)}" for k, v in alt["accuracy"].items())
        s.add(Paragraph(f"The '{alt['rule']}' rule gives a different mapping ({accs}).", cls="finding"))
    rows = []
    for comp, counts in zip(mp["components"], mp["contingency"]):
        rows.append([str(comp["component"]), str(comp["n_train_points"])] + [str(n) for n in counts]
                    + [Cell(comp["mapped_to"] or "-", strong=True), comp["majority_gesture"] or "-",
                       _pct(comp["share_of_mapped_gesture"])])
    s.add(Table(["component", "train points"] + [f"n({c})" for c in classes]
                + ["mapped to", "majority gesture", "share of mapped gesture"], rows))
    return s


def _note_z(notes: dict, figs) -> Section:
    s = Section("note-z", "(d) The z convention: camera depth vs wrist-relative z")
    z = notes.get("z_reference")
    if not z:
        return s.add(Paragraph("Not computed in this run."))
    used, other = z["used"], z["other"]
    s.add(Paragraph(f"This run uses z = {used}. MediaPipe reports z relative to the wrist, which removes the "
                    f"motion along the camera's axis; the experiment was refitted on the same landmarks with "
                    f"z = {other}."))
    if z.get("error") or other not in z["conventions"]:
        return s.add(Paragraph(f"The refit with z = {other} failed: {z.get('error')}", cls="finding"))
    a, b = z["conventions"]["camera"], z["conventions"]["wrist"]
    ratios = {g: a["mean_abs_raw_z_feature"][g] / b["mean_abs_raw_z_feature"][g]
              for g in a["mean_abs_raw_z_feature"] if b["mean_abs_raw_z_feature"].get(g)}
    if ratios:
        g = max(ratios, key=ratios.get)
        s.add(Paragraph(f"The z feature shrinks most for {g}: from {fmt(a['mean_abs_raw_z_feature'][g])} with camera "
                        f"depth to {fmt(b['mean_abs_raw_z_feature'][g])} wrist-relative ({ratios[g]:.1f}x smaller).",
                        cls="finding"))
    for split in ("test", "people"):
        if split in a["accuracy"] and split in b["accuracy"]:
            ra, rb = a["recall"][split], b["recall"][split]
            change = {c: abs((rb.get(c) or 0) - (ra[c] or 0)) for c in ra}
            worst = max(change, key=change.get)  # first of equal changes: class order
            recall = (f"the largest change in recall is {worst}: {fmt(ra[worst], 3)} (camera) -> {fmt(rb.get(worst), 3)} (wrist)"
                      if change[worst] > 0 else "recall is unchanged for every gesture")
            s.add(Paragraph(f"{split}: accuracy {fmt(a['accuracy'][split], 3)} (camera) vs {fmt(b['accuracy'][split], 3)} "
                            f"(wrist); {recall}.", cls="finding"))
    rows = []
    for split in ("train", "test", "people"):
        if split in a["accuracy"]:
            rows.append([f"accuracy {split}", fmt(a["accuracy"][split], 3), fmt(b["accuracy"].get(split), 3)])
    for split in ("train", "test"):
        if split in a["silhouette"]:
            rows.append([f"silhouette {split}", fmt(a["silhouette"][split]), fmt(b["silhouette"].get(split))])
            rows.append([f"ARI {split}", fmt(a["ari"][split]), fmt(b["ari"].get(split))])
    for split in ("people",):
        for c, r in (a["recall"].get(split) or {}).items():
            rows.append([f"recall {c} ({split})", fmt(r, 3), fmt((b["recall"].get(split) or {}).get(c), 3)])
    for c, v in a["mean_abs_raw_z_feature"].items():
        rows.append([f"mean |z feature| {c} (train)", fmt(v), fmt(b["mean_abs_raw_z_feature"].get(c))])
    s.add(Table(["metric", "z = camera", "z = wrist"], rows))
    for fig in figs:
        s.add(FigureBlock(fig))
    return s


def _notes_section(run: RunData, note_figs, prefix: str = "") -> Section:
    s = Section("notes", SECTION_TITLES["notes"])
    notes = run.results.get("reviewer_notes")
    if not notes or not notes.get("enabled", False):
        reason = (notes or {}).get("reason") or "the run's results.json has no reviewer_notes (made by an older version?)"
        s.add(Paragraph(f"Not computed: {reason}. Re-run with notes.enabled=true."))
        return s
    if prefix:
        s.add(Paragraph(prefix))
    s.subsections = [_note_time_order(notes), _note_silhouette(run, notes), _note_mapping(notes), _note_z(notes, note_figs)]
    return s


def _sweep_notes_table(groups) -> Table | None:
    keys = (
        ("variance: same prediction reversed (people)", ("time_order", "features", "variance", "splits", "people", "agreement")),
        ("temporal: same prediction reversed (people)", ("time_order", "features", "temporal", "splits", "people", "agreement")),
        ("between-video share of silhouette variance (train)", ("silhouette", "splits", "train", "between_video_share")),
        ("accuracy people, z = wrist", ("z_reference", "conventions", "wrist", "accuracy", "people")),
        ("accuracy people, z = camera", ("z_reference", "conventions", "camera", "accuracy", "people")),
    )

    def dig(d, path):
        for p in path:
            if not isinstance(d, dict) or p not in d:
                return None
            d = d[p]
        return d

    rows = []
    for label, path in keys:
        row = [label]
        for g in groups:
            vals = [dig(j.run.results.get("reviewer_notes") or {}, path) for j in g.completed]
            vals = [float(v) for v in vals if v is not None]
            m = mean_interval(vals, bounds=(0.0, 1.0))  # every row is a proportion
            row.append(f"{fmt(m.mean, 3)} {interval(m.low, m.high)} (n={len(vals)})" if vals else "-")
        rows.append(row)
    return Table(["note"] + [g.label for g in groups], rows, caption="reviewer-note numbers per group: mean [95 % interval over seeds]")


# --------------------------------------------------------------------------- 5. provenance


def _rel(path: Path, out_dir: Path) -> str:
    return os.path.relpath(path.resolve(), out_dir.resolve())


def _rerun_commands(overrides: list[str], git: dict, multirun: bool) -> str:
    """Shell lines that re-run the experiment into a fixed directory and report on it."""
    lines = []
    if git.get("commit"):
        lines.append(f"git checkout {git['commit']}")
        if git.get("dirty"):
            lines.append("# the run had uncommitted changes: " + ", ".join(git.get("dirty_files") or []))
    lines.append("make venv")
    target = "multirun/rerun" if multirun else "outputs/rerun"
    where = f"hydra.sweep.dir={target}" if multirun else f"hydra.run.dir={target}"
    lines.append(shlex.join([".venv/bin/repro", "run", *(["-m"] if multirun else []), *overrides, where]))
    lines.append(shlex.join([".venv/bin/repro", "report", target]))
    return "\n".join(lines)


def _yaml(obj) -> str:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False, default_flow_style=False, allow_unicode=True)


def _provenance_rows(run: RunData, out_dir: Path) -> list[list]:
    r = run.results
    prov = r.get("provenance") or {}
    git = prov.get("git") or {}
    cfg = r.get("config") or {}
    rows = [
        ["run directory", Cell(_rel(run.path, out_dir), code=True)],
        ["git commit", Cell(git.get("commit") or f"unknown ({git.get('reason') or 'not recorded by this run'})", code=True)],
        ["git branch", git.get("branch") or "-"],
        ["uncommitted changes", ("yes: " + ", ".join(git.get("dirty_files") or [])) if git.get("dirty")
         else ("no" if git.get("dirty") is False else "unknown")],
        ["command line", Cell(prov.get("command") or "not recorded (run from Python, not the repro command)", code=True)],
        [f"overrides (from {run.overrides_source})", Cell(" ".join(run.overrides) or "(none: defaults)", code=True)],
        ["dataset sha256", Cell(r.get("dataset_sha256") or "-", code=True)],
        ["seeds", Cell(", ".join(f"{k}={v}" for k, v in (("seed", cfg.get("seed")),
                                                           # runs recorded before model.random_state: model.seed
                                                           ("model.seed", (cfg.get("model") or {}).get("seed")),
                                                           ("model.random_state", (cfg.get("model") or {}).get("random_state")),
                                                           ("baseline.seed", (cfg.get("baseline") or {}).get("seed")))
                                 if v is not None), code=True)],
        ["experiment", str(cfg.get("experiment") or "-")],
    ]
    machine = prov.get("machine") or {}
    if machine:
        mem = machine.get("memory_bytes")
        rows.append(["machine", f"{machine.get('platform')}; {machine.get('cpu')} x {machine.get('cpu_count')}; "
                                f"{mem / 2**30:.1f} GiB" if mem else f"{machine.get('platform')}"])
    versions = r.get("versions") or {}
    rows.append(["package versions", Cell(", ".join(f"{k} {v}" for k, v in versions.items()), code=True)])
    timings = r.get("timings") or {}
    rows.append(["stage times (s)", ", ".join(f"{k} {v}" for k, v in timings.items())])
    if r.get("warnings"):
        rows.append(["data warnings", "; ".join(r["warnings"])])
    return rows


def _tracking_rows(pairs: list[tuple[str, str]]) -> list[list]:
    if not pairs:
        return [["MLflow", "none recorded in this run directory (tracking disabled, or the run predates it)"]]
    return [[f"MLflow {k}", Cell(v, code=True)] for k, v in pairs]


def _provenance_run(run: RunData, out_dir: Path) -> Section:
    s = Section("provenance", SECTION_TITLES["provenance"])
    rows = _provenance_rows(run, out_dir) + _tracking_rows(run.tracking)
    s.add(Table(["what", "value"], rows))
    git = (run.results.get("provenance") or {}).get("git") or {}
    s.add(Paragraph("To re-run this experiment and rebuild this report:"),
          Code(_rerun_commands(run.overrides, git, False), "sh"))
    s.add(Code(_yaml(run.config), "yaml", collapsed=True, summary="resolved config (config.yaml)"))
    return s


def _provenance_sweep(sweep: SweepData, rep: RunData | None, out_dir: Path) -> Section:
    s = Section("provenance", SECTION_TITLES["provenance"])
    rows = [["sweep directory", Cell(_rel(sweep.path, out_dir), code=True)],
            ["sweep overrides (multirun.yaml)", Cell(" ".join(sweep.sweep_overrides) or "not recorded", code=True)],
            ["jobs", f"{len(sweep.jobs)} ({len(sweep.completed)} completed)"],
            ["summary.csv / aggregate.csv", f"{'present' if sweep.summary is not None else 'absent'} / "
                                            f"{'present' if sweep.aggregate is not None else 'absent'}"]]
    rows += _tracking_rows(sweep.tracking) if sweep.tracking else []
    s.add(Table(["what", "value"], rows))
    if rep is not None:
        s.add(Paragraph(f"Representative job {rep.name}:"))
        s.add(Table(["what", "value"], _provenance_rows(rep, out_dir) + _tracking_rows(rep.tracking)))
        git = (rep.results.get("provenance") or {}).get("git") or {}
        overrides = sweep.sweep_overrides or rep.overrides
        s.add(Paragraph("To re-run the sweep and rebuild this report:"),
              Code(_rerun_commands(overrides, git, bool(sweep.sweep_overrides)), "sh"))
        s.add(Code(_yaml(rep.config), "yaml", collapsed=True, summary=f"resolved config of job {rep.name}"))
    return s


# --------------------------------------------------------------------------- assembly


def _built_at() -> str:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (_dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc) if epoch
            else _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0))
    return when.strftime("%Y-%m-%dT%H:%M:%SZ")


def _document(data, out_dir: Path) -> tuple[str, list[Section], list]:
    from repro.report import figures as F

    if isinstance(data, RunData):
        run_figs, note_figs = F.run_figures(data)
        sections = [
            _summary_run(data),
            _tables_section_run(data),
            _figures_section(run_figs),
            _notes_section(data, note_figs),
            _provenance_run(data, out_dir),
        ]
        title = f"Reproduction report: run {data.name}"
        return title, sections, run_figs + note_figs
    from repro.report.aggregate import group_jobs, varying_axes

    groups, source = group_jobs(data)
    rep = data.completed[0].run if data.completed else None
    axes = varying_axes(groups)
    sweep_figs = F.sweep_figures([g for g in groups if g.completed], axes) if data.completed else []
    run_figs, note_figs = F.run_figures(rep) if rep is not None else ([], [])
    notes = (_notes_section(rep, note_figs, f"Notes of the representative job {rep.name}; the table after them "
                                            "gives their main numbers for every group.")
             if rep is not None else Section("notes", SECTION_TITLES["notes"]).add(Paragraph("No completed job.")))
    if rep is not None and len(data.completed) > 1:
        notes.subsections.append(Section("note-groups", "Reviewer notes across the sweep").add(_sweep_notes_table(groups)))
    sections = [
        _summary_sweep(data, groups, source),
        _tables_section_sweep(data, groups, rep),
        _figures_section(run_figs, sweep_figs, rep.name if rep is not None else None),
        notes,
        _provenance_sweep(data, rep, out_dir),
    ]
    if axes:
        sections[2].blocks.insert(0, Paragraph("Ablation axes (overrides that differ between groups): " + ", ".join(axes) + "."))
    return f"Reproduction report: sweep {data.name}", sections, sweep_figs + run_figs + note_figs


def _block_kind(block) -> str:
    from repro.report import document as D

    for cls, name in ((D.Paragraph, "paragraph"), (D.Table, "table"), (D.FigureBlock, "figure"), (D.Code, "code")):
        if isinstance(block, cls):
            return name
    raise TypeError(f"unknown report block {type(block).__name__}")


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (lets the browser lay out before decoding)."""
    import struct

    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    return struct.unpack(">II", data[16:24])


def _env():
    from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

    env = Environment(
        loader=PackageLoader("repro.report", "templates"),
        autoescape=select_autoescape(enabled_extensions=("html", "html.j2"), default_for_string=True),
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    from repro.report import document as D

    env.filters.update(md_text=D.md_text, md_cell=D.md_cell, md_code=D.md_code, md_fence=D.md_fence)
    env.globals.update(b64=lambda data: base64.b64encode(data).decode("ascii"), block_kind=_block_kind,
                       png_size=_png_size)
    return env


def default_out_dir(path: str | Path) -> Path:
    """``reports/<name>``: the run's experiment name, else the directory's name."""
    path = Path(path)
    name = None
    results = path / RESULTS_FILE
    if results.is_file():
        import json

        try:
            name = (json.loads(results.read_text()).get("config") or {}).get("experiment")
        except (OSError, ValueError):
            name = None
    return Path("reports") / (name or path.resolve().name)


def _snapshot(reader: Reader, source: Path, dest: Path) -> None:
    """Copy the files the report read into ``dest`` (large CSVs gzip-compressed, mtime 0)."""
    if dest.exists():
        if not (dest / _SNAPSHOT_MARK).is_file():
            raise ReportInputError(f"{dest} exists and is not a report snapshot; refusing to replace it")
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    import json

    marker = {"note": "files copied by `repro report --snapshot`; replaced on the next build", "name": source.resolve().name}
    (dest / _SNAPSHOT_MARK).write_text(json.dumps(marker) + "\n")
    root = source.resolve()
    for path in reader.read:
        rel = path.resolve().relative_to(root)
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        data = path.read_bytes()
        if path.suffix == ".csv" and len(data) > _GZIP_ABOVE:
            target.with_name(target.name + ".gz").write_bytes(gzip.compress(data, compresslevel=9, mtime=0))
        else:
            target.write_bytes(data)


def build_report(path: str | Path, out: str | Path | None = None, *, snapshot: bool = False) -> Path:
    """Build the report of a run or sweep directory.

    Parameters
    ----------
    path : path
        A run directory (holds results.json) or a multirun sweep directory.
    out : path, optional
        Output directory; default ``reports/<name>`` (see :func:`default_out_dir`).
    snapshot : bool
        Copy the files the report reads into ``<out>/run/`` and build from that copy, so the
        report directory is self-sufficient and can be rebuilt byte-for-byte.

    Returns
    -------
    Path of ``index.html``.
    """
    path = Path(path)
    out_dir = Path(out) if out is not None else default_out_dir(path)
    data, reader = load(path)
    if snapshot:
        if out_dir.resolve() == path.resolve() or path.resolve() in out_dir.resolve().parents:
            raise ReportInputError(f"--snapshot: the output {out_dir} must not be inside the run directory {path}")
        _snapshot(reader, path, out_dir / "run")
        data, reader = load(out_dir / "run")
    out_dir.mkdir(parents=True, exist_ok=True)
    title, sections, figs = _document(data, out_dir)
    fig_dir = out_dir / "figures"
    if fig_dir.exists():
        for old in fig_dir.glob("*.png"):
            old.unlink()
    fig_dir.mkdir(exist_ok=True)
    for fig in figs:
        (fig_dir / fig.filename).write_bytes(fig.png)
    env = _env()
    context = {
        "title": title,
        "sections": sections,
        "built_at": _built_at(),
        "version": __version__,
        "kind": "run" if isinstance(data, RunData) else "sweep",
    }
    (out_dir / "index.html").write_text(env.get_template("report.html.j2").render(**context), encoding="utf-8")
    (out_dir / "report.md").write_text(env.get_template("report.md.j2").render(**context), encoding="utf-8")
    return out_dir / "index.html"
