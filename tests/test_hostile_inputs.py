"""The last hostile inputs of issue 21 (part 5): signals, files and output.

Each test is one probe that the code before this change failed: Ctrl-C at any moment, a Parquet
file with zeros written into it, a full disk under the cache and the report, ``repro cache clear``
pointed at nothing, a report of a results.json with a non-numeric metric, and spreadsheet
formulas in ids. A refusal is always exit 2 and one ``repro <command>: error:`` line naming the
file or field (tests/test_bad_input.py's ``assert_refused``).
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import pytest

import warm_repro
from test_bad_input import assert_refused, run_repro

ROOT = Path(__file__).resolve().parents[1]
REPRO = Path(sys.executable).with_name("repro")


def _messages(stderr: str) -> list[str]:
    """stderr without Hydra's timestamped log lines (``[2026-12-16 15:13:50,988][...]``)."""
    return [line for line in stderr.splitlines() if line.strip() and not line.startswith("[20")]


# --------------------------------------------------------------------------- SIGINT


def _job_running(run_dir: Path) -> bool:
    try:
        return json.loads((run_dir / "job.json").read_text()).get("status") == "running"
    except (OSError, ValueError):
        return False


# Moments of a run's life, each seen from outside: the child runs with PYTHONPROFILEIMPORTTIME=1,
# so stderr says when a module has been imported ("import time: ... | repro.app.cli"); the signal
# goes as soon as the moment's mark is seen (a fixed delay would land in different places on a
# loaded machine, or before any of repro's code runs).
MOMENTS = {
    "importing the command": lambda seen, run_dir: "repro.errors" in seen,  # cli.py's own imports
    "importing hydra": lambda seen, run_dir: "hydra.core" in seen,
    "registering the config": lambda seen, run_dir: "hydra" in seen and "repro.config.registration" in seen,
    "checking the config": lambda seen, run_dir: "repro.config.validation" in seen,  # Hydra composed, task started
    "running": lambda seen, run_dir: _job_running(run_dir),
}


@pytest.mark.parametrize("moment", list(MOMENTS))
def test_sigint_at_any_moment_is_one_line_and_exit_130(moment, tmp_path):
    """A real ``repro run`` process sent SIGINT while it imports, composes or runs (the last as
    soon as its job.json says ``running``). The code before this change printed a 30-67-line
    KeyboardInterrupt traceback and died of the signal (exit -2) anywhere before Hydra ran the task."""
    import threading

    run_dir = tmp_path / "run"
    env = {**os.environ, "REPRO_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPROFILEIMPORTTIME": "1"}
    proc = subprocess.Popen([str(REPRO), "run", "tracking=none", "metrics.timing_repeats=1", f"hydra.run.dir={run_dir}"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err_lines: list[str] = []
    reader = threading.Thread(target=lambda: err_lines.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 120
        while True:
            seen = {line.rsplit("|", 1)[-1].strip() for line in list(err_lines) if line.startswith("import time:")}
            if MOMENTS[moment](seen, run_dir):
                break
            assert proc.poll() is None and time.monotonic() < deadline, f"the run ended before {moment}"
            time.sleep(0.002)
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
        reader.join(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = "".join(line for line in err_lines if not line.startswith("import time:"))
    assert "Traceback" not in err, err
    assert proc.returncode == 130, (proc.returncode, err)
    lines = _messages(err)
    assert len(lines) == 1 and re.match(r"repro( run)?: interrupted while \w", lines[0]), lines
    assert not (run_dir / "results.json").exists()
    if (run_dir / "job.json").exists():  # a claimed run directory says it was interrupted
        job = json.loads((run_dir / "job.json").read_text())
        assert job["status"] == "killed" and "interrupted" in job["error"], job
        assert str(run_dir / "job.json") in lines[0] and "killed" in lines[0], lines
    if moment == "running":
        assert (run_dir / "job.json").exists()
        assert lines[0].startswith("repro run: interrupted while running"), lines


def test_a_job_record_left_running_by_an_interrupt_is_marked_killed(tmp_path, monkeypatch, capsys):
    """An interrupt that lands outside the job's own handler (just before or after it) still leaves
    job.json ``killed``: the command's handler marks a record this process left ``running``."""
    from repro.app import cli

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "job.json").write_text(json.dumps({"status": "running", "pid": os.getpid(), "run_key": "k"}))

    def interrupted(args):
        cli._interrupt.update(what="running", run_dir=run_dir)
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_main", interrupted)
    assert cli.main(["run"]) == 130
    job = json.loads((run_dir / "job.json").read_text())
    assert job["status"] == "killed" and job["run_key"] == "k"
    assert capsys.readouterr().err.strip() == f"repro run: interrupted while running ({run_dir / 'job.json'}: killed)"
    # another process's record is not this one's to rewrite
    (run_dir / "job.json").write_text(json.dumps({"status": "running", "pid": os.getpid() + 1}))
    assert cli.main(["run"]) == 130
    assert json.loads((run_dir / "job.json").read_text())["status"] == "running"


# --------------------------------------------------------------------------- Parquet written over

from test_bad_input import finished_run, long_table  # noqa: E402,F401  (fixtures: a small valid table, a finished run)


def _zero_mid_column(path: Path, column: str, n: int = 100) -> None:
    """Write ``n`` zero bytes over the middle of ``column``'s data in the Parquet file (page data,
    not the footer or a page header: the damage the issue found reads without error)."""
    import pyarrow.parquet as pq

    meta = pq.ParquetFile(path).metadata
    i = meta.schema.names.index(column)
    chunk = meta.row_group(0).column(i)
    first = chunk.dictionary_page_offset if chunk.has_dictionary_page else chunk.data_page_offset
    start = first + chunk.total_compressed_size // 2
    raw = bytearray(path.read_bytes())
    assert chunk.total_compressed_size > 4 * n and start + n < len(raw), chunk
    raw[start:start + n] = bytes(n)
    path.write_bytes(bytes(raw))


def _landmark_set(long):
    from repro.data.table import read_table

    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"hostile-{os.getpid()}.csv"
    try:
        long.to_csv(path, index=False)
        return read_table(path)
    finally:
        path.unlink(missing_ok=True)


def test_a_parquet_table_written_over_is_refused(long_table, tmp_path):
    """100 zero bytes in the middle of the ``y`` column: the code before this change read the
    file and ~17 ``y`` values silently became 0.0 or denormals; now the page checksum refuses it."""
    from repro.data.table import read_table, write_table
    from repro.errors import DataError

    data = _landmark_set(long_table)
    path = write_table(data, tmp_path / "t.parquet")
    assert np.array_equal(read_table(path).landmarks, data.landmarks, equal_nan=True)  # intact: as written
    _zero_mid_column(path, "y")
    with pytest.raises(DataError, match=re.escape(str(path)) + ".*checksum"):
        read_table(path)
    out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking=none", f"hydra.run.dir={tmp_path / 'run'}",
                    env={"REPRO_CACHE_DIR": str(tmp_path / "cache")})
    assert_refused(out, "run", re.escape(str(path)), "corrupt", "checksum")
    assert not (tmp_path / "run" / "results.json").exists()


def test_a_cache_frame_written_over_is_rebuilt_even_without_sha256_checks(tmp_path):
    """``cache.verify=false`` skips the sha256 of an entry's files; a Parquet frame written over is
    still caught (its pages' checksums) and the entry rebuilt instead of served."""
    import pandas as pd

    from repro.store.cache import CacheEntry, StageCache

    cache = StageCache(tmp_path, verify=False)
    frame = pd.DataFrame({"video_id": [f"v{i // 50}" for i in range(5000)], "y": np.random.default_rng(0).normal(size=5000)})
    key = "a" * 64
    cache.store("data", key, CacheEntry(frames={"meta": frame}))
    assert cache.load("data", key).frames["meta"].equals(frame)
    (parquet,) = cache.path("data", key).glob("*.parquet")
    _zero_mid_column(parquet, "y")
    assert cache.load("data", key) is None  # corrupt: removed, to be rebuilt
    assert not cache.path("data", key).exists()


# --------------------------------------------------------------------------- CSV formula injection

def _formula(cell: str) -> bool:
    """Whether a spreadsheet would evaluate this CSV cell (OWASP's list; a plain number is a number)."""
    if cell[:1] not in ("=", "+", "-", "@", "\t", "\r"):
        return False
    try:
        float(cell)
        return False
    except ValueError:
        return True


HOSTILE_IDS = ["=HYPERLINK(\"http://x\",\"y\")", "+SUM(1,2)", "-2+3", "@cmd", "\tx", "'=quoted", "'plain", "-5", "safe"]


def test_escape_cell_round_trips_every_text_and_defuses_formulas():
    from repro.store.table_files import FORMULA_START, escape_cell, unescape_cell

    texts = HOSTILE_IDS + ["", "'", "''", "'''=", "=", "-", "+", "@", "\r1", "'\t", "-0.5", "+1e3", "-.5", "-inf", "a=b"]
    for s in texts:
        escaped = escape_cell(s)
        assert unescape_cell(escaped) == s, s
        # what a spreadsheet sees: no formula start, unless the text is a plain number
        assert not escaped[:1] in FORMULA_START or s in ("-5", "-0.5", "+1e3", "-.5"), (s, escaped)
    assert escape_cell("=1+1") == "'=1+1" and escape_cell("-0.5") == "-0.5" and escape_cell("'plain") == "'plain"


def test_csv_text_escapes_text_cells_only():
    import pandas as pd

    from repro.store.table_files import csv_text

    frame = pd.DataFrame({"video_id": ["=1+1", "-x", "ok"], "value": [-0.5, 1.0, -2.0], "n": [-1, 2, 3]})
    lines = csv_text(frame).splitlines()
    assert lines == ["video_id,value,n", "'=1+1,-0.5,-1", "'-x,1.0,2", "ok,-2.0,3"]


@pytest.mark.parametrize("suffix", ["csv", "csv.gz", "parquet"])
def test_hostile_ids_round_trip_through_the_landmark_table(suffix, long_table, tmp_path):
    """Ids escaped in the CSV are read back as they were written (Parquet is not escaped)."""
    import csv as csv_module
    import gzip
    import io

    from repro.data.table import read_table, write_table

    long = long_table.copy()
    videos = list(dict.fromkeys(long["video_id"]))
    rename = {v: HOSTILE_IDS[i % len(HOSTILE_IDS)] + f"#{i}" for i, v in enumerate(videos)}
    long["video_id"] = long["video_id"].map(rename)
    long["person_id"] = "=" + long["person_id"]
    data = _landmark_set(long.assign(video_id=long["video_id"].str.replace("\t", "", regex=False)))
    path = write_table(data, tmp_path / f"t.{suffix}")
    back = read_table(path)
    assert list(back.meta["video_id"]) == list(data.meta["video_id"])
    assert list(back.meta["person_id"]) == list(data.meta["person_id"])
    assert np.array_equal(back.landmarks, data.landmarks, equal_nan=True)
    if suffix != "parquet":
        text = gzip.decompress(path.read_bytes()).decode() if suffix == "csv.gz" else path.read_text()
        cells = [c for row in list(csv_module.reader(io.StringIO(text)))[1:] for c in row]
        assert not [c for c in cells if _formula(c)], "a formula reached the file"


def test_a_foreign_table_keeps_ids_that_only_look_escaped(long_table, tmp_path):
    """A quote is only taken for the writer's escape before a formula character (or a quote):
    someone else's id ``'abc`` stays ``'abc``."""
    from repro.data.table import read_table

    long = long_table.assign(person_id="'" + long_table["person_id"])
    path = tmp_path / "foreign.csv"
    long.to_csv(path, index=False)
    assert set(read_table(path).meta["person_id"]) == set(long["person_id"])


def test_features_csv_and_summary_csv_defuse_formulas_in_ids(long_table, tmp_path):
    """features.csv of a run on a table whose ids are formulas, and a sweep's summary.csv with a
    formula in an error text and an override: every such cell quoted, numbers left numbers, and
    the report's reader gives the ids back as they were."""
    import csv as csv_module

    import pandas as pd

    from repro.app.report.load import Reader
    from repro.app.sweep_summary import write_summary

    long = long_table.copy()
    long["video_id"] = "=" + long["video_id"]
    long["person_id"] = "@" + long["person_id"]
    table = tmp_path / "t.csv"
    long.to_csv(table, index=False)
    run_dir = tmp_path / "run"
    out = run_repro("run", "data=landmarks", f"data.path={table}", "tracking=none", f"hydra.run.dir={run_dir}",
                    "metrics.timing_repeats=1", "notes.enabled=false", env={"REPRO_CACHE_DIR": str(tmp_path / "cache")})
    assert out.returncode == 0, out.stderr
    rows = list(csv_module.DictReader((run_dir / "features.csv").open()))
    assert rows and all(r["video_id"].startswith("'=") for r in rows)
    numbers = [float(v) for r in rows for k, v in r.items() if k not in ("video_id", "split", "gesture", "predicted")]
    assert min(numbers) < 0  # negative features are written as numbers, unquoted
    read = Reader(tmp_path).csv(run_dir / "features.csv")
    assert set(read["video_id"]) == set(long["video_id"])
    assert pd.api.types.is_float_dtype(read[[c for c in read.columns if c.startswith("f_")][0]])

    summary = tmp_path / "summary.csv"
    write_summary([{"job_num": 0, "overrides": ["data.path=-cmd", "model.tol=-0.5"], "status": "failed",
                    "error": "=cmd|' /C calc'!A0", "metrics": {"accuracy": -1.0}}], summary)
    row = next(csv_module.DictReader(summary.open()))
    assert row["data.path"] == "'-cmd" and row["error"].startswith("'=") and row["model.tol"] == "-0.5"
    assert row["accuracy"] == "-1.0"
    assert Reader(tmp_path).csv(summary)["error"].iloc[0] == "=cmd|' /C calc'!A0"


# --------------------------------------------------------------------------- full disks

# Every write under a directory goes to /dev/full, which fails each write with ENOSPC as a full
# disk does: no privileges, no LD_PRELOAD, any Linux. In a subprocess too (`_FULL_DISK_LAUNCHER`).
_FULL_DISK = '''
import builtins, io, os
_real_open = io.open
def _full_under(root):
    root = os.path.realpath(root)
    def open_(file, mode="r", *args, **kwargs):
        if isinstance(file, (str, bytes, os.PathLike)) and any(c in mode for c in "wax+"):
            path = os.path.realpath(os.fsdecode(file))
            if path == root or path.startswith(root + os.sep):
                return _real_open("/dev/full", mode.replace("x", "w").replace("a", "w"), *args, **kwargs)
        return _real_open(file, mode, *args, **kwargs)
    builtins.open = io.open = open_
'''
_FULL_DISK_LAUNCHER = _FULL_DISK + '''
import sys
_full_under(sys.argv[1])
from repro.app.cli import main
sys.exit(main(sys.argv[2:]))
'''


def _run_on_full_disk(full: Path, *args: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _FULL_DISK_LAUNCHER, str(full), *args], cwd=ROOT,
                          env={**os.environ, **env}, capture_output=True, text=True, timeout=300)


def test_the_simulated_full_disk_is_enospc():
    namespace: dict = {}
    exec(_FULL_DISK, namespace)
    import builtins
    import io

    saved = builtins.open, io.open
    try:
        namespace["_full_under"]("/nonexistent-root")
        with pytest.raises(OSError) as exc, open("/nonexistent-root/x.npy", "wb") as fh:
            fh.write(b"x" * 100_000)
        assert exc.value.errno == 28
    finally:
        builtins.open, io.open = saved


def test_a_cache_store_on_a_full_disk_names_the_entry_and_leaves_none(tmp_path, monkeypatch):
    """numpy writes .npy files with C fwrite, whose short write on a full disk was an OSError
    naming no path ("264600 requested and 32752 written"); now it is one StorageError naming the
    entry and the disk, and no entry (or temporary directory) is left."""
    from repro.store.cache import CacheEntry, StageCache
    from repro.errors import StorageError

    namespace: dict = {}
    exec(_FULL_DISK, namespace)
    import builtins
    import io

    monkeypatch.setattr(builtins, "open", builtins.open)  # restored after the test
    monkeypatch.setattr(io, "open", io.open)
    cache = StageCache(tmp_path / "cache")
    key = "b" * 64
    (tmp_path / "cache").mkdir()
    namespace["_full_under"](tmp_path / "cache")
    with pytest.raises(StorageError) as exc:
        cache.store("features", key, CacheEntry(arrays={"features": np.ones((1050, 21, 3))}, data={"n": 1}))
    message = str(exc.value)
    assert message.startswith(str(cache.path("features", key))), message
    assert "cannot store the features stage's cache entry: no space left on the device (disk full)" in message
    assert cache.load("features", key) is None
    assert cache.info()["entries"] == 0 and cache.info()["stale_temp"] == 0


def test_a_run_whose_cache_disk_is_full_is_one_line(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    run_dir = tmp_path / "run"
    done = _run_on_full_disk(cache, "run", "tracking=none", "metrics.timing_repeats=1", "notes.enabled=false",
                             f"hydra.run.dir={run_dir}", env={"REPRO_CACHE_DIR": str(cache)})
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    (line,) = _messages(done.stderr)
    assert line.startswith(f"repro run: error: {cache}/data/"), line
    assert "cache entry: no space left on the device (disk full)" in line, line
    assert not (run_dir / "results.json").exists()
    assert json.loads((run_dir / "job.json").read_text())["status"] == "failed"
    assert not [p for p in cache.rglob("*") if p.is_file()]


@pytest.mark.slow  # ~15 s: the report draws its figures before the first write fails
def test_a_report_on_a_full_disk_is_one_line_and_leaves_no_index(tmp_path, finished_run):
    out = tmp_path / "report"
    out.mkdir()
    (out / "index.html").write_text("the last build's report")  # must not survive a failed rebuild
    done = _run_on_full_disk(out, "report", str(finished_run), "--out", str(out), env={})
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    (line,) = _messages(done.stderr)
    assert re.match(rf"repro report: error: {re.escape(str(out))}/\S+: cannot write the report: no space left on the "
                    r"device \(disk full\)$", line), line
    assert not (out / "index.html").exists() and not (out / "report.md").exists()
    assert not list(out.rglob(".*.tmp-*"))


def test_a_real_full_disk_under_the_cache_is_one_line(tmp_path):
    """The same on a real 256 KiB tmpfs (needs mount rights; skipped without): short writes and
    pyarrow's own writer included."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = run_repro("run", "tracking=none", "metrics.timing_repeats=1", "notes.enabled=false",
                        f"hydra.run.dir={tmp_path / 'run'}", env={"REPRO_CACHE_DIR": str(mnt)})
        assert_refused(out, "run", re.escape(str(mnt)), "cache entry: no space left on the device")
        assert not (tmp_path / "run" / "results.json").exists()
        assert not [p for p in mnt.rglob("*") if p.is_file()]
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


# --------------------------------------------------------------------------- repro cache --dir


@pytest.mark.parametrize("target", ["missing", "file"])
def test_cache_commands_refuse_a_dir_that_is_not_one(target, tmp_path):
    """``--dir /nonexistent/x`` or a file said "removed 0 entries", exit 0, as if it had emptied a cache."""
    path = tmp_path / "nonexistent" / "x"
    if target == "file":
        path = tmp_path / "a-file"
        path.write_text("not a cache")
    for action in ("clear", "info"):
        out = run_repro("cache", action, "--dir", str(path), env={})
        assert_refused(out, "cache", re.escape(str(path)), "no such directory" if target == "missing" else "not a directory")
    assert not (tmp_path / "nonexistent").exists()
    if target == "file":
        assert path.read_text() == "not a cache"


def test_cache_clear_removes_nothing_it_did_not_create(tmp_path):
    """An empty ``data/`` of a project root, and a directory that only looks like a temporary
    directory of a dead writer, are kept; a real leftover of a dead writer is removed."""
    from repro.store.cache import CacheEntry, StageCache

    root = tmp_path / "project"
    (root / "data").mkdir(parents=True)  # a project's (empty) data directory, a stage's name
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    lookalike = root / "model" / "ab" / f".tmp-{pid}-0123abcd"
    (lookalike / "notes").mkdir(parents=True)
    (lookalike / "thesis.tex").write_text("mine")
    cache = StageCache(root)
    cache.store("features", "c" * 64, CacheEntry(arrays={"f": np.zeros(3)}))
    leftover = cache.path("features", "d" * 64).parent / f".tmp-{pid}-89abcdef"
    leftover.mkdir(parents=True)
    (leftover / "f.npy").write_bytes(b"half")
    out = warm_repro.run_repro("cache", "clear", "--dir", str(root), cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "removed 1 entry and 1 stale temporary dir(s)" in out.stdout, out.stdout
    assert (root / "data").is_dir()
    assert (lookalike / "thesis.tex").read_text() == "mine" and (lookalike / "notes").is_dir()
    assert not leftover.exists() and not (root / "features").exists()


# --------------------------------------------------------------------------- report of a tampered results.json


@pytest.mark.parametrize("field, value", [
    ("metrics.silhouette_train", "high"),  # the probe: a traceback in figures.silhouette_plot
    ("metrics.accuracy_test", float("nan")),
    ("claims.0.mean", "0.9"),
    ("classes", "pick,push"),
    ("em_trace.1", "x"),
    ("confusion.train.0.0", None),
])
def test_report_refuses_results_it_cannot_draw_before_drawing(field, value, finished_run, tmp_path):
    import shutil

    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    results = json.loads((run_dir / "results.json").read_text())
    *parents, last = field.split(".")
    node = results
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    (run_dir / "results.json").write_text(json.dumps(results))  # NaN written as JSON's NaN, which Python reads
    out_dir = tmp_path / "report"
    out = run_repro("report", str(run_dir), "--out", str(out_dir), env={})
    shown = re.sub(r"\.(\d+)", r"[\1]", field)  # claims.0.mean -> claims[0].mean
    assert_refused(out, "report", re.escape(str(run_dir / "results.json")), re.escape(f"'{shown}'"), "expected")
    assert not out_dir.exists()


def test_an_interrupt_wrapped_by_python_is_still_one_line_and_exit_130(monkeypatch, capsys):
    """Python re-raises a KeyboardInterrupt met inside a class's ``__set_name__`` (as while Hydra's
    modules are imported) as a RuntimeError caused by it; that is still the user's Ctrl-C."""
    from repro.app import cli

    def wrapped(_args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error calling __set_name__ on 'Field' instance") from exc

    monkeypatch.setattr(cli, "_main", wrapped)
    assert cli.main(["run"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err

    def broken(_args):
        raise RuntimeError("a real bug")

    monkeypatch.setattr(cli, "_main", broken)
    with pytest.raises(RuntimeError, match="a real bug"):
        cli.main(["run"])
