"""`repro report`: contents, escaping, byte stability, sweeps, errors, the committed sample and a
real headless browser."""
from __future__ import annotations

import html
import io
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, SMALL, run_cli
from numerics import RENDERED_FIELDS, SIMULATOR_FIELDS, assert_same_values

from repro.app.report.build import SECTION_TITLES, TIMESTAMP_PATTERNS, build_report

XSS = "<script>alert(1)</script>"
CLAIM_IDS = [c["id"] for c in yaml.safe_load((ROOT / "conf" / "paper" / "claims.yaml").read_text())["claims"]]
RUN_FIGURES = ("claim_distributions", "feature_distributions", "scatter", "gmm_ellipses", "em_trace", "silhouette", "confusion", "z_reference")
SAMPLE = ROOT / "reports" / "paper_tables"


def _strip_timestamps(text: str) -> str:
    for pattern in TIMESTAMP_PATTERNS:
        text = re.sub(pattern, "<TIMESTAMP>", text)
    return text


def _assert_png(path: Path) -> None:
    from PIL import Image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    with Image.open(io.BytesIO(data)) as im:
        im.verify()
    with Image.open(io.BytesIO(data)) as im:
        assert im.size[0] > 100 and im.size[1] > 100
        assert len(im.getcolors(maxcolors=1 << 16) or [0, 0]) > 2, f"{path.name} is a flat image"


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """A real small multirun through the CLI: 2 seeds x 2 covariance types.

    Every job also carries ``data.path='<script>...'``: synthetic data ignores ``data.path``, so
    the runs succeed and the value reaches .hydra/overrides.yaml and the resolved config, both of
    which the report shows. One more job directory imitates a failed job (overrides written by
    Hydra, no results.json). One multirun process serves both the run and the sweep tests; its
    jobs run in that process (Hydra's basic launcher: no worker pays the imports again; the
    joblib launcher has its own tests in test_sweep.py).
    """
    out = tmp_path_factory.mktemp("sweep") / "sweep"
    proc = run_cli("run", "-m", *SMALL, "seed=0,1", "model.covariance_type=full,diag", f"data.path='{XSS}'",
                   "hydra/launcher=basic", f"hydra.sweep.dir={out}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    overrides = yaml.safe_load((out / "0" / ".hydra" / "overrides.yaml").read_text())
    failed = out / "4"
    (failed / ".hydra").mkdir(parents=True)
    (failed / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([o.replace("seed=0", "seed=2") for o in overrides]))
    return out


@pytest.fixture(scope="module")
def run_dir(sweep_dir):
    """Job 0 of the sweep: a complete run directory written by `repro run`."""
    return sweep_dir / "0"


@pytest.fixture(scope="module")
def report(run_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "r"
    index = build_report(run_dir, out)
    return index


def test_report_has_every_claim_section_and_figure(report):
    text = report.read_text()
    md = report.with_name("report.md").read_text()
    headings = [html.unescape(h) for h in re.findall(r"<h2>(.*?)</h2>", text)]
    assert headings == list(SECTION_TITLES.values())  # every section, in order
    md_headings = re.findall(r"^## (.*)$", md, flags=re.M)
    assert len(md_headings) == len(SECTION_TITLES)
    for claim in CLAIM_IDS:
        assert f"<code>{claim}</code>" in text, claim
        assert f"`{claim}`" in md, claim
    for sub in ("Table II analogue", "Table III", "Table IV", "Real-time accuracy", "(a) The variance feature",
                "(b) What the silhouette", "(c) The component-to-gesture", "(d) The z convention"):
        assert sub in html.unescape(text) and sub in md, sub
    figures = report.parent / "figures"
    import base64

    for name in RUN_FIGURES:
        path = figures / f"{name}.png"
        assert path.is_file() and path.stat().st_size > 1000, name
        _assert_png(path)
        assert base64.b64encode(path.read_bytes()).decode() in text, f"{name} not embedded in index.html"
        assert f"](figures/{name}.png)" in md
    assert "src=\"http" not in text and "href=\"http" not in text  # self-contained: no network


def test_report_quotes_the_run_not_recomputed_numbers(report, run_dir):
    results = json.loads((run_dir / "results.json").read_text())
    text = html.unescape(report.read_text())
    m = results["metrics"]
    assert f"{m['silhouette_train']:.4f}" in text and f"{m['baseline_silhouette_test']:.4f}" in text
    assert results["dataset_sha256"] in text
    notes = results["reviewer_notes"]
    n = sum(s["n_clips"] for s in notes["time_order"]["features"]["variance"]["splits"].values())
    same = sum(s["same_prediction"] for s in notes["time_order"]["features"]["variance"]["splits"].values())
    assert f"variance: {same} of {n} held-out clips kept their prediction" in text
    assert "[0.865, 0.989]" in text  # the paper's 48/50 with its Wilson interval
    assert results["provenance"]["command"].startswith("repro run -m ") and "hydra.sweep.dir" in results["provenance"]["command"]


def test_user_text_is_escaped(report):
    text = report.read_text()
    assert "<script" not in text.lower()  # no script element at all, the override included
    assert html.escape(XSS, quote=False) in text or "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    md = report.with_name("report.md").read_text()
    # In Markdown the value may only appear inside code (spans or fenced blocks), where a code
    # host shows it literally; anywhere else it must be entity-escaped.
    outside = re.sub(r"^(`{3,})[^\n]*\n.*?^\1\s*$", "", md, flags=re.S | re.M)
    outside = re.sub(r"(`+)(?!`).*?(?<!`)\1(?!`)", "", outside)
    assert "<script" not in outside.lower()
    assert XSS in md  # it is shown (as code), not dropped


def test_two_builds_are_byte_identical_except_timestamps(run_dir, report, tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")  # and the timestamp can be pinned
    again = build_report(run_dir, tmp_path / "again")
    assert '<time class="built" datetime="1970-01-01T00:00:00Z">' in again.read_text()
    for name in ("index.html", "report.md"):
        first, second = (report.parent / name).read_text(), (again.parent / name).read_text()
        assert _strip_timestamps(first) == _strip_timestamps(second), name
        assert _strip_timestamps(first) != first  # the timestamp pattern matched something
    a = sorted(p.name for p in (report.parent / "figures").iterdir())
    b = sorted(p.name for p in (again.parent / "figures").iterdir())
    assert a == b
    for name in a:
        assert (report.parent / "figures" / name).read_bytes() == (again.parent / "figures" / name).read_bytes(), name


def test_cli_errors_name_the_directory_and_what_was_expected(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    bad = run_cli("report", str(empty))
    assert bad.returncode == 2
    assert str(empty) in bad.stderr and "results.json" in bad.stderr
    missing = run_cli("report", str(tmp_path / "nope"))
    assert missing.returncode == 2 and "no such directory" in missing.stderr
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "results.json").write_text("{not json")
    garbled = run_cli("report", str(broken))
    assert garbled.returncode == 2 and "not valid JSON" in garbled.stderr and "results.json" in garbled.stderr
    assert not (tmp_path / "reports").exists()


def test_a_directory_of_unrelated_folders_is_refused_fast(run_dir, tmp_path):
    """Neither a run nor a sweep -- even with run directories a few levels down -- is exit 2
    with one line, decided from the top level alone (the scan that used to build a
    "sweep" of 180 jobs out of /tmp is never started)."""
    import time

    from repro.app.report.load import ReportInputError, load

    junk = tmp_path / "junk"
    for name in ("a/b/c", "pytest-of-x/0", "notes", "cache/.hydra"):
        (junk / name).mkdir(parents=True)
    for i in range(200):  # a deep tree of real run directories under unrelated folders
        shutil.copytree(run_dir, junk / "a" / "b" / f"run{i}", ignore=shutil.ignore_patterns("*.csv"))
    start = time.perf_counter()
    with pytest.raises(ReportInputError, match="neither a run nor a sweep"):
        load(junk)
    assert time.perf_counter() - start < 0.5
    proc = run_cli("report", str(junk), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and str(junk) in proc.stderr
    assert not (tmp_path / "out").exists()


def test_the_cli_refuses_a_directory_before_loading_the_report(tmp_path):
    """`repro report` on a directory that is neither a run nor a sweep exits 2 before pandas,
    scipy, jinja2, matplotlib or mlflow are imported (their imports made the refusal take
    seconds); a run directory is still accepted by the same check."""
    import subprocess
    import sys

    (tmp_path / "junk" / "0").mkdir(parents=True)  # a numbered folder that is not a job
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "results.json").write_text("{}")
    code = ("import sys; from repro.app.cli_tools import report_main; from repro.app.report.kind import refusal; "
            "rc = report_main([sys.argv[1]]); "
            "print(rc, [m for m in ('pandas', 'scipy', 'jinja2', 'matplotlib', 'mlflow') if m in sys.modules], "
            "refusal(sys.argv[2]))")
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path / "junk"), str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert proc.stdout.split() == ["2", "[]", "None"], proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and "neither a run nor a sweep" in proc.stderr


def test_sweep_report_opens_with_one_comparison_table_of_group_verdicts(sweep_dir, tmp_path):
    """The first table of a sweep report is claims x groups, each cell the verdict of
    judge_claims over that group's replicates; per-group tables follow under their own heading."""
    from repro.claims import judge_claims
    from repro.app.report.aggregate import group_jobs
    from repro.app.report.load import load_sweep

    index = build_report(sweep_dir, tmp_path / "s", attach=False)
    md = index.with_name("report.md").read_text()
    summary = next(part for part in md.split("\n## ") if part.startswith(SECTION_TITLES["summary"]))
    first_table = summary[summary.index("| claim |"):].split("\n\n")[0].replace("\\_", "_")
    header = first_table.splitlines()[0]
    assert "model.covariance_type=full (2 of 3)" in header and "model.covariance_type=diag (2 of 2)" in header
    assert summary.index("| claim |") < summary.index("Per-group details")
    groups, _ = group_jobs(load_sweep(sweep_dir))
    full = next(g for g in groups if g.label == "model.covariance_type=full")
    runs = [j.run for j in full.completed]
    expected = judge_claims(runs[0].config["paper"]["claims"], [r.results["metrics"] for r in runs],
                            undefined=[r.results.get("undefined") or {} for r in runs],
                            calibrated=runs[0].config["data"].get("calibrated_claims") or [],
                            data_source=runs[0].config["data"]["source"],
                            min_replicates=runs[0].config["paper"]["min_replicates"])
    columns = [c.strip() for c in header.strip("|").split("|")]
    col = columns.index("model.covariance_type=full (2 of 3)")
    for line in first_table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        claim = next(c for c in expected if f"`{c['id']}`" == cells[0])
        assert cells[col].startswith(claim["verdict"] + ":"), (cells, claim["verdict"])
    assert len(first_table.splitlines()) - 2 == len(expected)


def test_cli_snapshot_to_default_dir_rebuilds_identically(run_dir, tmp_path):
    """`repro report RUN --snapshot` from another directory: outputs/reports/<name>/, inputs copied beside."""
    proc = run_cli("report", str(run_dir), "--snapshot", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "outputs" / "reports" / run_dir.name
    assert proc.stdout.strip() == str(Path("outputs") / "reports" / run_dir.name / "index.html")
    assert not (tmp_path / "reports").exists()
    assert "KiB" in proc.stderr
    snap = out / "run"
    assert (snap / "results.json").is_file() and (snap / ".hydra" / "overrides.yaml").is_file()
    assert (snap / "features.csv.gz").is_file()  # large CSVs are stored compressed
    first = _strip_timestamps((out / "index.html").read_text())
    assert "<code>run</code>" in first  # the report points at its own copy
    # rebuilding in place from the snapshot alone gives the same report
    shutil.rmtree(out / "figures")
    again = build_report(snap, out)
    assert _strip_timestamps(again.read_text()) == first
    (tmp_path / "other" / "run").mkdir(parents=True)
    from repro.app.report.load import ReportInputError

    with pytest.raises(ReportInputError, match="not a report snapshot"):
        build_report(run_dir, tmp_path / "other", snapshot=True)


def test_default_report_dir_is_under_outputs_next_to_the_run(tmp_path, monkeypatch):
    """Without --out: outputs/reports/<name> beside the run's outputs/ (or multirun/), else the
    working directory's outputs/ -- never reports/ (the committed samples' folder)."""
    from repro.app.report.build import default_out_dir

    proj, elsewhere = tmp_path / "proj", tmp_path / "elsewhere"
    run = proj / "outputs" / "run" / "2026-12-18" / "10-00-00"
    sweep_job = proj / "multirun" / "abl" / "0"
    loose = tmp_path / "loose-run"
    for d in (run, sweep_job, loose, elsewhere):
        d.mkdir(parents=True)
    (run / "results.json").write_text(json.dumps({"config": {"experiment": "paper_tables"}}))
    monkeypatch.chdir(elsewhere)
    assert default_out_dir(run) == proj / "outputs" / "reports" / "paper_tables"
    assert default_out_dir(sweep_job.parent) == proj / "outputs" / "reports" / "abl"
    assert default_out_dir(loose) == Path("outputs") / "reports" / "loose-run"
    monkeypatch.chdir(proj)  # from the project itself: relative, as typed
    assert default_out_dir(Path("outputs/run/2026-12-18/10-00-00")) == Path("outputs/reports/paper_tables")
    monkeypatch.chdir(ROOT)  # from the checkout root: not the committed reports/
    assert default_out_dir(loose) == Path("outputs") / "reports" / "loose-run"


# --------------------------------------------------------------------------- sweeps


def test_sweep_report_groups_seeds_and_plots_each_axis(sweep_dir, tmp_path):
    index = build_report(sweep_dir, tmp_path / "s")
    text = html.unescape(index.read_text())
    md = index.with_name("report.md").read_text()
    headings = [html.unescape(h) for h in re.findall(r"<h2>(.*?)</h2>", index.read_text())]
    assert headings == list(SECTION_TITLES.values())
    assert "5 job(s), 4 completed, in 2 group(s)" in text
    assert "group model.covariance_type=full: 3 job(s), 2 completed" in text
    assert "(n=2)" in text  # means over the two seeds
    assert "failed" in text and "no results.json" in text  # the failed job is listed
    for claim in CLAIM_IDS:
        assert f"`{claim}`" in md
    axis = tmp_path / "s" / "figures" / "axis_00_model_covariance_type.png"
    assert axis.is_file()
    _assert_png(axis)
    assert "Reviewer notes across the sweep" in text
    # the group mean in the report is the mean of the jobs' own values
    values = []
    for job in ("0", "2"):  # seeds 0 and 1 with covariance full (Hydra's job order)
        r = json.loads((sweep_dir / job / "results.json").read_text())
        assert r["config"]["model"]["covariance_type"] == "full"
        values.append(r["metrics"]["silhouette_train"])
    assert f"{sum(values) / 2:.4f} [" in text


def test_sweep_statistics_come_from_aggregate_csv_when_it_matches(sweep_dir, tmp_path):
    import pandas as pd

    from repro.app.report.aggregate import group_jobs
    from repro.app.report.load import load_sweep

    copy = tmp_path / "sweep"
    shutil.copytree(sweep_dir, copy)
    (copy / "aggregate.csv").unlink(missing_ok=True)  # written by the sweep callback (repro.app.sweep)
    groups, source = group_jobs(load_sweep(copy))
    assert "computed from the per-job results.json" in source
    full = next(g for g in groups if g.label == "model.covariance_type=full")
    st = full.stat("silhouette_train")
    assert st.n == 2 and st.source == "per-job results.json" and st.low < st.mean < st.high
    rows = [{"overrides": "model.covariance_type=full", "n": 2, "silhouette_train_mean": 0.123456,
             "silhouette_train_ci_low": 0.1, "silhouette_train_ci_high": 0.2},
            {"overrides": "model.covariance_type=diag", "n": 2, "silhouette_train_mean": 0.654321,
             "silhouette_train_ci_low": 0.6, "silhouette_train_ci_high": 0.7}]
    pd.DataFrame(rows).to_csv(copy / "aggregate.csv", index=False)
    groups, source = group_jobs(load_sweep(copy))
    assert source == "aggregate.csv of the sweep directory"
    full = next(g for g in groups if g.label == "model.covariance_type=full")
    st = full.stat("silhouette_train")
    assert (st.mean, st.low, st.high, st.source) == (0.123456, 0.1, 0.2, "aggregate.csv")
    # a metric aggregate.csv lacks falls back to the jobs' values
    assert full.stat("accuracy_test").source == "per-job results.json"
    pd.DataFrame(rows[:1]).to_csv(copy / "aggregate.csv", index=False)  # a group missing: not used
    assert "could not be matched" in group_jobs(load_sweep(copy))[1]
    # summary.csv gives a failed job its status and error
    pd.DataFrame([{"job_num": 4, "status": "failed", "error": "ConfigError: boom"}]).to_csv(copy / "summary.csv", index=False)
    job = next(j for j in load_sweep(copy).jobs if j.name == "4")
    assert (job.status, job.reason, job.run) == ("failed", "ConfigError: boom", None)


def test_sweep_without_a_completed_job_still_reports(sweep_dir, tmp_path):
    only_failed = tmp_path / "sweep"
    shutil.copytree(sweep_dir / "4", only_failed / "0")
    index = build_report(only_failed, tmp_path / "s")
    text = html.unescape(index.read_text())
    assert "1 job(s), 0 completed" in text and "No completed job" in text
    assert [html.unescape(h) for h in re.findall(r"<h2>(.*?)</h2>", index.read_text())] == list(SECTION_TITLES.values())


# --------------------------------------------------------------------------- committed sample


def _sample_present() -> None:
    if not (SAMPLE / "run" / "results.json").is_file():
        pytest.fail(f"no committed sample report in {SAMPLE}: run `make reproduce` and commit reports/")


def test_committed_sample_report_matches_current_code(tmp_path):
    """Rebuilding the committed report from its committed inputs gives the committed bytes
    (report.md and figures/; index.html, the same report inlined, is not committed)."""
    _sample_present()
    copy = tmp_path / SAMPLE.name
    shutil.copytree(SAMPLE, copy, ignore=shutil.ignore_patterns("index.html"))
    build_report(copy / "run", copy)
    assert (copy / "index.html").is_file()
    stale = "the committed report differs from what the current code builds: run `make sample-report` and commit reports/"
    assert _strip_timestamps((copy / "report.md").read_text()) == _strip_timestamps((SAMPLE / "report.md").read_text()), stale
    built = sorted(p.name for p in (copy / "figures").iterdir())
    assert built == sorted(p.name for p in (SAMPLE / "figures").iterdir()), stale
    for name in built:
        assert (copy / "figures" / name).read_bytes() == (SAMPLE / "figures" / name).read_bytes(), (name, stale)
    size = sum(p.stat().st_size for p in SAMPLE.rglob("*") if p.is_file())
    assert size < 2 * 1024 * 1024, f"the committed sample report is {size / 1e6:.1f} MB"


_CLAIM_LABELS = ("heading", "ci_kind", "paper_interval_kind")
"""How the report names a claim and its intervals: words, not results (a sample may not have them)."""


def _comparable(results: dict) -> dict:
    """results.json without what legitimately differs between two runs of the same config."""
    from repro.run.experiment import TIMING_METRICS

    # cache: which stages were served from the stage cache; run_key: includes the code version
    out = {k: v for k, v in results.items() if k not in ("provenance", "timings", "versions", "cache", "run_key")}
    from repro.config import RUN_KEY_EXCLUDE

    # tracking / cache / sweep settings: where a run is recorded (paths differ per machine)
    out["config"] = {k: v for k, v in results["config"].items() if k not in RUN_KEY_EXCLUDE}
    out["metrics"] = {k: v for k, v in results["metrics"].items() if k not in TIMING_METRICS}
    if results.get("replicates"):  # the headline replicate carries the run's timings too
        out["replicates"] = [{**r, "metrics": {k: v for k, v in r["metrics"].items() if k not in TIMING_METRICS}}
                             for r in results["replicates"]]
    out["claims"] = [{k: v for k, v in c.items() if k not in _CLAIM_LABELS}
                     for c in results["claims"] if c["metric"] not in TIMING_METRICS]
    paper = out["config"].get("paper") or {}
    if paper.get("claims"):
        out["config"] = {**out["config"], "paper": {**paper, "claims": [
            {k: v for k, v in c.items() if k not in _CLAIM_LABELS} for c in paper["claims"]]}}
    # the detection probe needs the MediaPipe environment: whether it ran is about the machine
    out["undefined"] = {k: v for k, v in results.get("undefined", {}).items() if k not in TIMING_METRICS}
    if "robot" in results:  # the robot stage's wall-clock fields (episode seconds, latency)
        from repro.app.robot_stage import without_wall_clock

        out["robot"] = without_wall_clock(results["robot"])
    return out


def _without_rendering(robot: dict) -> dict:
    """The robot section without the filmstrips' rendered images (renderer- and CPU-dependent
    pixels, tests/numerics.py RENDERED_FIELDS); whether each strip was rendered stays."""
    strips = robot.get("filmstrips", {}).get("strips", {})
    if not strips:
        return robot
    kept = {name: {k: (bool(v) if k in RENDERED_FIELDS else v) for k, v in strip.items()}
            for name, strip in strips.items()}
    return {**robot, "filmstrips": {**robot["filmstrips"], "strips": kept}}


def test_committed_sample_run_is_what_the_default_reproduction_gives(tmp_path):
    """Re-running the committed run's overrides with the current code reproduces its results."""
    _sample_present()
    from conftest import compose
    from repro.app.extensions import EXTENSIONS  # the robot stage and detection probe, as `repro run` has them
    from repro.run.pipeline import run_pipeline

    overrides = yaml.safe_load((SAMPLE / "run" / ".hydra" / "overrides.yaml").read_text()) or []
    results = run_pipeline(compose("run", overrides), tmp_path / "run", extensions=EXTENSIONS)
    committed = json.loads((SAMPLE / "run" / "results.json").read_text())
    # decisions exact, floats to FLOAT_RTOL, what MuJoCo simulates to SIMULATOR_RTOL
    # (docs/determinism.md); a JSON round trip first, as the committed side went through one
    got, want = (json.loads(json.dumps(_comparable(r))) for r in (results, committed))
    if "robot" in want:
        got["robot"], want["robot"] = _without_rendering(got["robot"]), _without_rendering(want["robot"])
    assert_same_values(got, want, "results", approx_keys=SIMULATOR_FIELDS)


# --------------------------------------------------------------------------- browser


@pytest.fixture(scope="session")
def chromium():
    from repro.app.report.browser import find_chromium

    exe = find_chromium()
    if exe is None and shutil.which("apt-get") and os.geteuid() == 0:
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True, timeout=600)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], env=env, capture_output=True, timeout=1200)
        exe = find_chromium()
    if exe is None and os.environ.get("CI") == "true":  # CI installs it (scripts/cluster/cluster.sh install)
        pytest.fail("CI=true but no Chromium: the browser checks of the report must run in CI")
    if exe is None:
        pytest.skip("Chromium is not installed and could not be installed (apt-get install -y chromium as root)")
    return exe


@pytest.mark.slow
def test_report_in_headless_chromium(report, chromium, tmp_path):
    from repro.app.report.browser import check_page, is_blank

    check = check_page(report, chromium=chromium)
    assert check.problems == [], check.problems
    assert check.headings == list(SECTION_TITLES.values())
    assert len(check.images) == len(RUN_FIGURES) and not check.broken_images
    assert check.title.startswith("Reproduction report")
    (tmp_path / "first-screen.png").write_bytes(check.screenshot)
    assert not is_blank(check.screenshot)


@pytest.mark.slow
def test_browser_check_catches_network_scripts_and_blank_pages(report, chromium, tmp_path):
    """The check itself can fail: a page that reaches out, runs a script or shows nothing."""
    from repro.app.report.browser import check_page

    bad = tmp_path / "bad.html"
    bad.write_text(report.read_text().replace(
        "</main>", '<img src="http://127.0.0.1:9/x.png" alt="remote"><script>console.error("boom")</script></main>'))
    problems = check_page(bad, chromium=chromium).problems
    assert any("network request: http://127.0.0.1:9/x.png" in p for p in problems)
    assert any("inline script" in p.lower() for p in problems)  # blocked by the report's CSP
    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body></body></html>")
    assert "the first screen is blank" in check_page(blank, chromium=chromium).problems


def test_first_screen_counts_only_measured_claims(report, run_dir):
    """The summary's first table holds exactly the measured claims; every other class sits in
    the 'not evidence' table; the lead sentence is the verdict engine's own summary line."""
    from repro.claims import EVIDENCE, summary_line

    results = json.loads((run_dir / "results.json").read_text())
    text = html.unescape(report.read_text())
    summary = text[text.index('<section id="summary"'):text.index('<section id="tables"')]
    assert summary_line(results["claims"]) in summary
    measured_table, other_table = summary.split("<table")[1:3]
    for c in results["claims"]:
        where = measured_table if c["class"] == EVIDENCE else other_table
        assert f"<code>{c['id']}</code>" in where, c["id"]
        assert f"<code>{c['id']}</code>" not in (other_table if where is measured_table else measured_table)
    assert "claim_distributions" in summary  # the strip plot of the replicate values


def test_readme_findings_are_generated_from_the_committed_results():
    """README's 'what the reproduction finds' is the committed sample's claims, not prose from memory."""
    from repro.app.report.findings import main

    assert main(["--check"]) == 0


def test_one_colour_per_gesture_in_every_figure():
    """A gesture's colour does not depend on the run's class order; a component takes its
    mapped gesture's colour; nothing else (ablation series, single lines) uses a gesture colour."""
    from repro.app.report import figures, figures_sweep
    from repro.app.report.palette import SERIES_PALETTE, UNMAPPED, component_colours, gesture_colours

    a = gesture_colours(["wave", "pick", "stack", "push"])
    b = gesture_colours(["push", "stack", "pick", "wave"])
    assert a == b and len(set(a.values())) == 4
    assert gesture_colours(["wave", "clap"])["clap"] not in a.values()
    comps = component_colours([0, 1, 2], {"0": "stack", "1": "wave"}, ["wave", "pick", "stack", "push"])
    assert comps == {0: a["stack"], 1: a["wave"], 2: UNMAPPED}
    assert not set(SERIES_PALETTE) & set(a.values())
    for module in (figures, figures_sweep):
        source = Path(module.__file__).read_text()
        assert not re.search(r'color="#(?!bbbbbb|999999|888888)[0-9a-f]{6}"', source), f"a colour outside the palette module in {module.__name__}"


@pytest.mark.slow  # builds the committed sample's report and opens it in Chromium (~15 s)
def test_first_claim_row_is_above_the_fold_at_1366x768(chromium, tmp_path):
    """The committed sample at 1366x768: the verdict table starts the page (its first claim row
    entirely visible without scrolling), the table of contents comes after it, and nothing makes
    the page scroll sideways (wide tables scroll inside their box)."""
    from repro.app.report.browser import check_page
    from repro.app.report.first_screen import FIRST_SCREEN_ID

    index = build_report(ROOT / "reports" / "paper_tables" / "run", tmp_path / "report", attach=False)
    first_row = f"#{FIRST_SCREEN_ID}-table tbody tr"
    check = check_page(index, chromium=chromium, width=1366, height=768, boxes=(first_row, "nav", "main"))
    assert check.problems == [], check.problems
    row, nav = check.boxes[first_row], check.boxes["nav"]
    assert row is not None and 0 <= row["top"] and row["bottom"] <= 768, row
    assert nav["top"] >= row["bottom"]  # the contents below the verdicts
    assert check.scroll_width <= 1366
    assert check.headings[0] == SECTION_TITLES[FIRST_SCREEN_ID]
    # the screenshot shows it too: the verdict colours (ok green, mixed amber) are on the first screen
    import numpy as np
    from PIL import Image

    shot = np.asarray(Image.open(io.BytesIO(check.screenshot)).convert("RGB"))
    assert shot.shape == (768, 1366, 3)
    for colour in ((0x1a, 0x7f, 0x37), (0x9a, 0x67, 0x00)):
        assert (shot == colour).all(axis=2).any(), colour


def _judged_sample_claims():
    """Every claim of the current conf/paper/claims.yaml judged over the committed sample's
    replicate metrics (the fields a run writes today: heading, ci_kind, paper_interval_kind)."""
    from repro.claims import judge_claims

    results = json.loads((ROOT / "reports" / "paper_tables" / "run" / "results.json").read_text())
    specs = yaml.safe_load((ROOT / "conf" / "paper" / "claims.yaml").read_text())["claims"]
    reps = results["replicates"]
    return judge_claims(specs, [r["metrics"] for r in reps], undefined=[r.get("undefined") or {} for r in reps],
                        data_source="synthetic")


def test_interval_kinds_say_what_each_rule_computes():
    """CI_KINDS is what the rules put in ``ci``: a t-interval of the replicate values, or the
    Wilson interval of the pooled count (a wrong label fails here)."""
    from repro.claims import CI_KINDS
    from repro.evaluation.stats import mean_interval, metric_bounds, proportion_interval

    claims = _judged_sample_claims()
    assert {c["rule"] for c in claims} <= set(CI_KINDS)
    checked = set()
    for c in claims:
        assert c["ci_kind"] == CI_KINDS[c["rule"]].kind
        kind, (low, high) = c["ci_kind"], c["ci"]
        if kind is None or low is None:
            continue
        if kind.startswith("Student-t") and c["rule"] in ("predictive", "at_least", "at_most", "within"):
            m = mean_interval(c["values"], bounds=metric_bounds(c["metric"]))
            assert (low, high) == pytest.approx((m.low, m.high)), c["id"]
            checked.add("t")
        elif kind.startswith("Wilson") and c["rule"] == "rate_at_least":
            k, n = c["details"]["successes"], c["details"]["trials"]
            assert (low, high) == pytest.approx(proportion_interval(k, n)) and c["n"] == n, c["id"]
            checked.add("wilson")
    assert checked == {"t", "wilson"}


def test_first_screen_rows_label_intervals_and_take_any_verdicts():
    from repro.app.report.document import Table
    from repro.app.report.first_screen import VerdictRow, first_screen, rows_from_claims

    claims = _judged_sample_claims()
    rows = rows_from_claims(claims)
    measured = [c for c in claims if c["class"] == "measured"]
    assert [r.claim_id for r in rows] == [c["id"] for c in measured] and rows
    by_id = {r.claim_id: r for r in rows}
    rt = by_id["realtime_accuracy"]
    assert rt.heading == "Real-time accuracy over 50 people"  # the plain-language heading, not the statement
    assert "(Wilson 95 % of 48/50)" in rt.paper  # the paper's interval by its kind ...
    assert "(Student-t 95 % of the mean per-replicate rate)" in rt.measured  # ... and ours by its own
    assert "n = 20 replicates" in rt.measured and "beta-binomial predictive 95 %" in rt.measured
    robot = next(c for c in claims if c["id"] == "robot_executes_tasks")
    robot = dict(robot, **{"class": "measured", "mean": 0.875, "ci": [0.53, 0.98], "n": 8})
    (rrow,) = rows_from_claims([robot])
    assert "Wilson 95 % of the pooled rate" in rrow.measured and "n = 8 trials" in rrow.measured
    # a verdict from elsewhere (judged across worlds) fills the same table
    section = first_screen([VerdictRow("x", "Some claim", "robust: consistent", "0.5", "0.51 [0.4, 0.6] (t)",
                                       note="in 3 of 3 worlds", verdict_cls="ok")], lead="one world row")
    (table,) = [b for b in section.blocks if isinstance(b, Table)]
    assert table.id == "verdicts-table"
    assert table.rows[0][1].text == "robust: consistent (in 3 of 3 worlds)" and table.rows[0][1].cls == "ok"


@pytest.mark.slow  # builds the committed sample's report (~15 s)
def test_report_puts_the_verdicts_above_the_contents(tmp_path):
    """Rendered HTML and Markdown: the verdict table comes before the table of contents (HTML) and
    before section 1 (Markdown)."""
    index = build_report(ROOT / "reports" / "paper_tables" / "run", tmp_path / "r", attach=False)
    page = index.read_text()
    assert page.index('id="verdicts-table"') < page.index("<nav") < page.index('<section id="summary"')
    md = (tmp_path / "r" / "report.md").read_text()
    assert md.index("## Verdicts at a glance") < md.index("## Summary: the paper's claims")


@pytest.mark.slow  # a sweep report in Chromium (~20 s)
def test_sweep_report_first_screen_and_no_sideways_scroll(sweep_dir, chromium, tmp_path):
    """A sweep's report opens with the verdict table too (one row per measured claim, the groups'
    verdicts in it), and its wide claims-by-group table scrolls inside its box, not the page."""
    from repro.app.report.browser import check_page
    from repro.app.report.first_screen import FIRST_SCREEN_ID

    index = build_report(sweep_dir, tmp_path / "s", attach=False)
    first_row = f"#{FIRST_SCREEN_ID}-table tbody tr"
    check = check_page(index, chromium=chromium, width=1366, height=768, boxes=(first_row, "nav"))
    assert check.problems == [], check.problems
    row = check.boxes[first_row]
    assert row is not None and row["bottom"] <= 768 and check.boxes["nav"]["top"] >= row["bottom"]
    assert check.scroll_width <= 1366, check.scroll_width
    page = html.unescape(index.read_text())
    first = page[page.index(f'id="{FIRST_SCREEN_ID}-table"'):page.index("<nav")]
    assert "model.covariance_type=full: " in first and "model.covariance_type=diag: " in first
