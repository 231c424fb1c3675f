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

import pytest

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
    "checking the config": lambda seen, run_dir: "repro.validation" in seen,  # Hydra composed, task started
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
