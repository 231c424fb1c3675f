"""Report section 2: the paper's tables re-made (Tables II-IV, timing, real-time accuracy)."""
from __future__ import annotations

from repro.app.report.cells import SECTION_TITLES, accuracy_text, undefined_reason
from repro.app.report.document import Cell, Paragraph, Section, Table, fmt, interval
from repro.app.report.load import RunData, SweepData
from repro.app.report.section_summary import stat_text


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
        rows.append([name, fmt(p), fmt(value) if value is not None else f"- ({undefined_reason(run, f'{prefix}silhouette_{split}')})",
                     fmt(diff), fmt(m.get(f"{prefix}ari_{split}")), fmt(m.get(f"{prefix}nmi_{split}")),
                     accuracy_text(run, acc_prefix, split)])
    rows.append(["baseline K-means clusters, voted like the GMM", "-", "-", "-", "-", "-", accuracy_text(run, "baseline_kmeans_", split)])
    rows.append(["supervised reference (same features)", "-", "-", "-", "-", "-", accuracy_text(run, "reference_", split)])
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
    why = undefined_reason(run, "detection_time_s_per_frame") or (claim or {}).get("reason") or "not measured in this run"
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


def tables_section_run(run: RunData) -> Section:
    s = Section("tables", SECTION_TITLES["tables"])
    s.subsections = _tables_run(run)
    return s


_GROUP_METRICS = (
    ("silhouette_train", "silhouette train"), ("baseline_silhouette_train", "baseline silhouette train"),
    ("silhouette_test", "silhouette test"), ("baseline_silhouette_test", "baseline silhouette test"),
    ("accuracy_test", "accuracy test"), ("accuracy_people", "accuracy people"),
)


def tables_section_sweep(sweep: SweepData, groups, rep: RunData | None) -> Section:
    s = Section("tables", SECTION_TITLES["tables"])
    g = s.sub("groups", "Tables III/IV and real-time accuracy by group: mean [95 % interval over seeds]")
    rows = []
    for group in groups:
        row = [Cell(group.label, code=True), str(len(group.completed))]
        for metric, _ in _GROUP_METRICS:
            row.append(stat_text(group.stat(metric)))
        rows.append(row)
    g.add(Table(["group", "seeds"] + [label for _, label in _GROUP_METRICS], rows))
    if rep is not None:
        s.subsections += _tables_run(rep, f" (representative job {rep.name})")
    return s
