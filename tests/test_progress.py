"""Progress lines (repro.app.progress): a real small sweep with its output piped, quiet mode, the
rate-limited lines of a loop of many steps."""
from __future__ import annotations

import logging
import re

import pytest

from conftest import SMALL, run_cli
from repro.app.progress import Progress, clock_text, iterate

JOB_LINE = re.compile(r"\[(\d+)/(\d+)\] job (\d+) (ok|skipped|failed) \d+\.\d s, elapsed (\d+:\d\d)(?:, ETA (\d+:\d\d))?$")


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_clock_text():
    assert [clock_text(s) for s in (0, 9.6, 62, 3725)] == ["0:00", "0:10", "1:02", "1:02:05"]


def test_lines_are_rate_limited_and_the_last_step_always_shows(caplog):
    clock = _Clock()
    bar = Progress(10, "push", unit="episodes", min_interval=5.0, clock=clock)
    with caplog.at_level(logging.INFO, logger="repro.progress"):
        for _ in range(10):
            clock.t += 1.5
            bar.update()
    lines = [r.getMessage() for r in caplog.records if r.name == "repro.progress"]
    # a step every 1.5 s: the first (1.5 s), the first at least 5 s later (step 5, 7.5 s), again
    # (step 9, 13.5 s), and the last
    assert lines == ["[1/10] push episodes, elapsed 0:02, ETA 0:14",
                     "[5/10] push episodes, elapsed 0:08, ETA 0:08",
                     "[9/10] push episodes, elapsed 0:14, ETA 0:02",
                     "[10/10] push episodes, elapsed 0:15"]


def test_a_growing_total_and_an_unknown_one():
    clock = _Clock()
    bar = Progress(0, "calibrate", unit="fits", clock=clock)
    clock.t += 4
    bar.update()
    assert bar.line() == "[1/?] calibrate fits, elapsed 0:04"  # no ETA without a total
    bar.total = 5
    assert bar.line() == "[1/5] calibrate fits, elapsed 0:04, ETA 0:16"


def test_iterate_logs_first_and_last_item(caplog):
    with caplog.at_level(logging.INFO, logger="repro.progress"):
        assert list(iterate(range(50), total=50, desc="robot", unit="videos")) == list(range(50))
    lines = [r.getMessage() for r in caplog.records if r.name == "repro.progress"]
    assert lines[0].startswith("[1/50] robot videos, elapsed") and lines[-1].startswith("[50/50] robot videos")
    assert len(lines) <= 3  # a fast loop: not one line per item


@pytest.mark.slow  # two 3-job sweeps, ~40 s under load
def test_sweep_prints_one_line_per_finished_job_when_piped(tmp_path):
    """stdout and stderr are pipes here (not a terminal): the lines still come, one per job."""
    sweep = tmp_path / "s"
    proc = run_cli("run", "-m", *SMALL, "tracking=none", "seed=0,1,2", f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = (proc.stdout + proc.stderr).splitlines()
    found = [m for line in out if (m := JOB_LINE.search(line))]
    assert [(int(m[1]), int(m[2])) for m in found] == [(1, 3), (2, 3), (3, 3)]
    # ok, or skipped where another test of the session registered the same job's result first
    assert sorted(int(m[3]) for m in found) == [0, 1, 2] and {m[4] for m in found} <= {"ok", "skipped"}
    assert found[0][6] and found[1][6] and found[2][6] is None  # an ETA until the last job
    done = [i for i, line in enumerate(out) if "sweep done: 3 jobs, " in line]
    assert done and done[0] > max(i for i, line in enumerate(out) if JOB_LINE.search(line))

    # quiet (another sweep directory, so its jobs run again or reuse the first one's results):
    # no INFO line, no progress line on the console; only the final one
    quiet_dir = tmp_path / "q"
    again = run_cli("run", "-m", *SMALL, "tracking=none", "seed=0,1,2", f"hydra.sweep.dir={quiet_dir}", "-q")
    assert again.returncode == 0, again.stderr[-2000:]
    lines = [line for line in (again.stdout + again.stderr).splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("sweep done: 3 jobs, ") and str(quiet_dir / "summary.csv") in lines[0], lines
    assert "[INFO]" in (quiet_dir / "0" / "run.log").read_text()  # the log file keeps what the console hides


def test_quiet_single_run_prints_only_its_final_line(tmp_path):
    run_dir = tmp_path / "r"
    proc = run_cli("run", *SMALL, "tracking=none", f"hydra.run.dir={run_dir}", "--quiet")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == ""
    assert proc.stderr.strip().splitlines() == [f"repro run: done; results in {run_dir}"]
    loud = run_cli("run", *SMALL, "tracking=none", f"hydra.run.dir={tmp_path / 'r2'}")
    assert "results in" in loud.stdout + loud.stderr and "done; results in" not in loud.stdout + loud.stderr


@pytest.mark.parametrize("flag", ["-q"])
def test_quiet_still_shows_errors(tmp_path, flag):
    proc = run_cli("run", *SMALL, "tracking=none", "model.n_components=-3", f"hydra.run.dir={tmp_path / 'r'}", flag)
    assert proc.returncode == 2 and "n_components" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow  # robosuite episodes, ~25-60 s
def test_robot_episodes_show_progress_when_piped(tmp_path):
    """The robot stage said nothing while its episodes ran unless stderr was a terminal."""
    proc = run_cli("robot", "robot.episodes=2", "robot.tasks=[pick]", "tracking=none", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout + proc.stderr
    assert re.search(r"\[1/2\] pick episodes, elapsed \d+:\d\d, ETA \d+:\d\d", out), out[-2000:]
    assert re.search(r"\[2/2\] pick episodes, elapsed \d+:\d\d$", out, re.M), out[-2000:]
