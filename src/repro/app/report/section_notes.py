"""Report section 4: the reviewer notes the run computed (time order, silhouette, mapping, z)."""
from __future__ import annotations

from repro.app.report.cells import SECTION_TITLES, percent
from repro.app.report.document import Cell, FigureBlock, Paragraph, Section, Table, fmt, interval
from repro.app.report.load import RunData
from repro.evaluation.stats import mean_interval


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
                         f"{sp['same_prediction']} ({percent(sp['agreement'])})",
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
                     fmt(e["accuracy"], 3), percent(e["between_video_share"])])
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
            s.add(Paragraph(f"{split}: {percent(share)} of the variance of the per-sample silhouette values lies "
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
                    f"({percent(mp['agreement'])}) lie in a component mapped to their own gesture.", cls="finding"))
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
                       percent(comp["share_of_mapped_gesture"])])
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


def notes_section(run: RunData, note_figs, prefix: str = "") -> Section:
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


def sweep_notes_table(groups) -> Table | None:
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
