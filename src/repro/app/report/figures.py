"""The report's figures of one run, drawn with matplotlib's Agg canvas from what the run wrote.

Every figure is drawn from a run's files (features.csv, model.json, silhouette_samples.csv,
results.json): nothing is fitted or measured here. The canvas, PNG encoding and
:class:`~repro.app.report.figure_canvas.Figure` record are :mod:`repro.app.report.figure_canvas`;
a sweep's figures are :mod:`repro.app.report.figures_sweep`.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from repro.app.report.figure_canvas import Figure, new_figure, render_png, use_report_style
from repro.app.report.palette import SERIES_PALETTE, component_colours, gesture_colours

__all__ = ["RUN_FIGURES", "NOTE_FIGURES", "run_figures"]

_PAIRS = ((0, 1), (0, 2), (1, 2))


def _feature_columns(frame) -> list[str]:
    return [c for c in frame.columns if c.startswith("f_")]


def _gesture_colour(classes: list[str]) -> dict[str, str]:
    return gesture_colours(classes)


def _component_colour(run, components) -> dict[int, str]:
    """Each component in its mapped gesture's colour (repro.app.report.palette)."""
    return component_colours(components, run.results.get("mapping", {}), run.results["classes"])


# --------------------------------------------------------------------------- single-run figures


def feature_distributions(run) -> Figure | None:
    """Per-gesture distribution of each feature per landmark (the paper's Fig. 5/6 analogue)."""
    frame = run.features
    if frame is None:
        return None
    train = frame[frame["split"] == "train"]
    cols = _feature_columns(frame)[:3]
    classes = run.results["classes"]
    colours = _gesture_colour(classes)
    fig = new_figure(7.5, 1.9 * len(cols) + 0.4)
    axes = fig.subplots(len(cols), 1, sharex=True, squeeze=False)[:, 0]
    landmarks = np.sort(train["landmark"].unique())
    for ax, col in zip(axes, cols):
        for g in classes:
            sub = train[train["gesture"] == g]
            q = sub.groupby("landmark")[col].quantile([0.25, 0.5, 0.75]).unstack().reindex(landmarks)
            ax.fill_between(landmarks, q[0.25], q[0.75], color=colours[g], alpha=0.2, linewidth=0)
            ax.plot(landmarks, q[0.5], color=colours[g], marker="o", markersize=2.5, linewidth=1.2, label=g)
        ax.set_ylabel(col)
        ax.axhline(0, color="#999999", linewidth=0.5)
    axes[-1].set_xticks(landmarks)
    axes[-1].set_xlabel("landmark (0 wrist, 4 thumb tip, 8 index tip, 12 middle tip, 16 ring tip, 20 pinky tip)")
    axes[0].legend(ncol=len(classes), loc="upper right", frameon=False)
    more = len(_feature_columns(frame)) - len(cols)
    fig.suptitle("Training features per landmark and gesture: median and inter-quartile band"
                 + (f" (first 3 of {len(cols) + more} feature columns)" if more else ""))
    caption = (f"Normalised features of the {train['video_id'].nunique()} training videos as the GMM saw "
               "them (features.csv), one line per gesture: median over the gesture's videos, band from "
               "the 25th to the 75th percentile.")
    return Figure("feature_distributions", "Per-gesture feature distributions per landmark", caption, render_png(fig))


def scatter(run) -> Figure | None:
    """Training points in the three 2-D projections, coloured by component and by true gesture."""
    frame = run.features
    if frame is None:
        return None
    cols = _feature_columns(frame)[:3]
    if len(cols) < 2:
        return None
    train = frame[frame["split"] == "train"]
    classes = run.results["classes"]
    colours = _gesture_colour(classes)
    mapping = run.results.get("mapping", {})
    pairs = [p for p in _PAIRS if p[1] < len(cols)]
    fig = new_figure(7.5, 5.0)
    axes = fig.subplots(2, len(pairs), squeeze=False)
    comps = np.sort(train["component"].unique())
    comp_colours = _component_colour(run, comps)
    for j, (a, b) in enumerate(pairs):
        top, bottom = axes[0, j], axes[1, j]
        for k in comps:
            sub = train[train["component"] == k]
            top.scatter(sub[cols[a]], sub[cols[b]], s=3, color=comp_colours[int(k)], alpha=0.6,
                        linewidths=0, label=f"component {k} -> {mapping.get(str(k), '?')}")
        for g in classes:
            sub = train[train["gesture"] == g]
            bottom.scatter(sub[cols[a]], sub[cols[b]], s=3, color=colours[g], alpha=0.6, linewidths=0, label=g)
        for ax in (top, bottom):
            ax.set_xlabel(cols[a])
            ax.set_ylabel(cols[b])
    axes[0, 0].set_title("coloured by most responsible component", loc="left")
    axes[1, 0].set_title("coloured by true gesture", loc="left")
    axes[0, -1].legend(markerscale=3, frameon=False, loc="best")
    axes[1, -1].legend(markerscale=3, frameon=False, loc="best")
    caption = (f"All {len(train)} training points (one per landmark per video) in each pair of feature "
               "axes. Top: colour = the GMM component with the highest responsibility (features.csv "
               "'component'); bottom: colour = the video's true gesture.")
    return Figure("scatter", "Training points by component and by gesture", caption, render_png(fig))


def _full_covariances(model: dict) -> np.ndarray | None:
    clf = model["classifier"]
    kind = clf["params"]["covariance_type"]
    means = np.asarray(clf["means"], dtype=float)
    cov = np.asarray(clf["covariances"], dtype=float)
    K, d = means.shape
    if kind == "full":
        return cov
    if kind == "diag":
        return np.stack([np.diag(c) for c in cov])
    if kind == "spherical":
        return np.stack([np.eye(d) * c for c in cov])
    if kind == "tied":
        return np.broadcast_to(cov, (K, d, d))
    return None


def ellipses(run) -> Figure | None:
    """GMM components as 1- and 2-sigma ellipses in the 2-D projections of the feature space."""
    from matplotlib.patches import Ellipse

    if run.model is None or run.features is None:
        return None
    clf = run.model["classifier"]
    if clf["params"].get("granularity", "points") != "points":
        return None  # the components live in the 63-d video space: no per-landmark projection
    means = np.asarray(clf["means"], dtype=float)
    covs = _full_covariances(run.model)
    cols = _feature_columns(run.features)
    if covs is None or means.shape[1] != len(cols) or len(cols) < 2:
        return None
    train = run.features[run.features["split"] == "train"]
    mapping = run.results.get("mapping", {})
    weights = clf["weights"]
    pairs = [p for p in _PAIRS if p[1] < len(cols)]
    fig = new_figure(7.5, 2.7)
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    comp_colours = _component_colour(run, range(len(means)))
    for ax, (a, b) in zip(axes, pairs):
        ax.scatter(train[cols[a]], train[cols[b]], s=2, color="#bbbbbb", linewidths=0)
        for k, (mu, cov) in enumerate(zip(means, covs)):
            sub = cov[np.ix_([a, b], [a, b])]
            vals, vecs = np.linalg.eigh(sub)
            vals = np.clip(vals, 0, None)
            angle = float(np.degrees(np.arctan2(vecs[1, -1], vecs[0, -1])))
            colour = comp_colours[k]
            for n_sigma, style in ((1, "-"), (2, "--")):
                ax.add_patch(Ellipse((mu[a], mu[b]), 2 * n_sigma * np.sqrt(vals[-1]), 2 * n_sigma * np.sqrt(vals[0]),
                                     angle=angle, fill=False, color=colour, linestyle=style, linewidth=1.2))
            ax.plot(mu[a], mu[b], marker="x", color=colour, markersize=6,
                    label=f"{k} -> {mapping.get(str(k), '?')} (w={weights[k]:.2f})")
        ax.set_xlabel(cols[a])
        ax.set_ylabel(cols[b])
    axes[-1].legend(frameon=False, loc="best")
    caption = ("Fitted GMM (model.json): each component's mean (x) and its marginal covariance in the "
               "projection as 1-sigma (solid) and 2-sigma (dashed) ellipses, over the training points "
               "(grey); the legend gives the gesture each component is mapped to and its weight.")
    return Figure("gmm_ellipses", "GMM components in 2-D projections", caption, render_png(fig))


def em_trace(run) -> Figure | None:
    """Mean log-likelihood of the training points per EM iteration."""
    trace = run.results.get("em_trace") or []
    if not trace:
        return None
    fig = new_figure(4.5, 2.6)
    ax = fig.subplots()
    ax.plot(np.arange(len(trace)), trace, marker="o", markersize=3, color=SERIES_PALETTE[0])
    ax.set_xlabel("EM iteration (0 = initial parameters)")
    ax.set_ylabel("mean log-likelihood")
    m = run.results["metrics"]
    converged = "converged" if m.get("em_converged") else "did not converge"
    ax.set_title(f"{m.get('em_n_iter', len(trace))} iterations, {converged}", loc="left")
    caption = "Mean log-likelihood of the training points under the parameters entering each EM iteration (results.json em_trace)."
    return Figure("em_trace", "EM log-likelihood", caption, render_png(fig))


def silhouette_plot(run) -> Figure | None:
    """Per-sample silhouette values by component, train and test (the classic knife plot)."""
    samples = run.silhouette_samples
    if samples is None or not len(samples):
        return None
    splits = [s for s in ("train", "test") if (samples["split"] == s).any()]
    mapping = run.results.get("mapping", {})
    fig = new_figure(7.5, 3.4)
    axes = fig.subplots(1, len(splits), squeeze=False)[0]
    for ax, split in zip(axes, splits):
        sub = samples[samples["split"] == split]
        y = 0
        for k in np.sort(sub["component"].unique()):
            vals = np.sort(sub.loc[sub["component"] == k, "silhouette"].to_numpy())
            ys = np.arange(y, y + len(vals))
            ax.fill_betweenx(ys, 0, vals, color=_component_colour(run, [k])[int(k)], linewidth=0)
            ax.text(-0.02, y + len(vals) / 2, f"{k}->{mapping.get(str(k), '?')}", ha="right", va="center", fontsize=7)
            y += len(vals) + max(2, len(sub) // 100)
        score = run.results["metrics"].get(f"silhouette_{split}")  # the run's score, not re-averaged here
        if score is not None:
            ax.axvline(score, color=SERIES_PALETTE[0], linestyle="--", linewidth=1)
        ax.set_xlim(min(-0.3, float(sub["silhouette"].min()) - 0.05), 1.0)
        ax.set_yticks([])
        ax.set_xlabel("silhouette value")
        ax.set_title(f"{split}: {len(sub)} points, silhouette score {'-' if score is None else f'{score:.4f}'}", loc="left")
    caption = ("Silhouette value of every point (silhouette_samples.csv), grouped by the component "
               "that labels it, sorted; the dashed line is the run's silhouette score (their mean). Labels "
               "are the model's own components, not the gestures.")
    return Figure("silhouette", "Per-sample silhouette", caption, render_png(fig))


_CONFUSION_MODELS = (
    ("", "proposed GMM"),
    ("baseline_kmeans_", "baseline K-means vote"),
    ("baseline_", "baseline SVM"),
    ("reference_", "supervised reference"),
)


def confusion(run) -> Figure | None:
    """Confusion matrices (rows true, columns predicted) of every model on the held-out splits."""
    conf = run.results.get("confusion") or {}
    classes = run.results["classes"]
    splits = [s for s in ("test", "people") if s in conf]
    models = [(p, name) for p, name in _CONFUSION_MODELS if any(f"{p}{s}" in conf for s in splits)]
    if not splits or not models:
        return None
    fig = new_figure(7.5, 2.3 * len(splits) + 0.6)
    axes = fig.subplots(len(splits), len(models), squeeze=False)
    for i, split in enumerate(splits):
        for j, (prefix, name) in enumerate(models):
            ax = axes[i, j]
            matrix = conf.get(f"{prefix}{split}")
            if matrix is None:
                ax.set_axis_off()
                continue
            m = np.asarray(matrix)
            ax.imshow(m, cmap="Blues", vmin=0, vmax=max(1, m.max()))
            for (r, c), v in np.ndenumerate(m):
                ax.text(c, r, str(v), ha="center", va="center", fontsize=7,
                        color="white" if v > m.max() / 2 else "black")
            ax.set_xticks(range(len(classes)), classes, rotation=45, ha="right")
            ax.set_yticks(range(len(classes)), classes if j == 0 else [])
            acc = run.results["metrics"].get(f"{prefix}accuracy_{split}")
            ax.set_title(f"{name}\n{split}: accuracy {'-' if acc is None else f'{acc:.3f}'}", fontsize=7)
            if i == len(splits) - 1:
                ax.set_xlabel("predicted")
            if j == 0:
                ax.set_ylabel("true")
            ax.spines[:].set_visible(False)
    caption = ("Confusion matrices from results.json (rows: true gesture, columns: predicted) on the "
               "held-out test videos and the real-time 'people' split: the proposed GMM with landmark "
               "voting, the Maharani baseline (K-means clusters voted like the GMM; SVM on per-video "
               "vectors) and a supervised reference on the same features.")
    return Figure("confusion", "Confusion matrices", caption, render_png(fig))


def z_reference(run) -> Figure | None:
    """Mean raw z feature per gesture under the camera and wrist-relative z conventions."""
    notes = (run.results.get("reviewer_notes") or {}).get("z_reference") or {}
    conventions = notes.get("conventions") or {}
    if len(conventions) < 2:
        return None
    classes = run.results["classes"]
    fig = new_figure(4.8, 2.6)
    ax = fig.subplots()
    width = 0.38
    for i, (name, summary) in enumerate(sorted(conventions.items())):
        vals = [summary["mean_abs_raw_z_feature"].get(c, np.nan) for c in classes]
        ax.bar(np.arange(len(classes)) + (i - 0.5) * width, vals, width, label=f"z = {name}",
               color=SERIES_PALETTE[i % len(SERIES_PALETTE)])
    ax.set_yscale("log")
    ax.set_xticks(range(len(classes)), classes)
    ax.set_ylabel("mean |raw z feature| (train)")
    ax.legend(frameon=False)
    caption = ("Size of the z feature (e.g. the variance of depth) per gesture, averaged over landmarks and "
               "training videos, with z in the camera frame and relative to the wrist (MediaPipe's "
               "convention); from results.json reviewer_notes.z_reference (log scale).")
    return Figure("z_reference", "The z feature under both z conventions", caption, render_png(fig))


RUN_FIGURES: tuple[Callable, ...] = (feature_distributions, scatter, ellipses, em_trace, silhouette_plot, confusion)
NOTE_FIGURES: tuple[Callable, ...] = (z_reference,)


def run_figures(run) -> tuple[list[Figure], list[Figure]]:
    """Figures of one run: (figures section, reviewer-notes figures); missing inputs skip a figure."""
    use_report_style()
    main = [f for f in (fn(run) for fn in RUN_FIGURES) if f is not None]
    notes = [f for f in (fn(run) for fn in NOTE_FIGURES) if f is not None]
    return main, notes
