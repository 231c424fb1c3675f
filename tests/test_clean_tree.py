"""`make reproduce` leaves `git status` clean: it writes only under outputs/ and git-ignored stores.

Runs the Makefile's own `reproduce` recipe in a temporary clone of the committed tree, on a tiny
config (REPRO_OVERRIDES), with this checkout's virtual environment (`make -o` keeps make from
rebuilding environments and fetching the MediaPipe clip; the detection probe is switched off).
The clone is the project root of the run (REPRO_CONF_DIR), so any write to a project path --
conf/, reports/, data/ -- lands in the clone and shows in its `git status`.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, SMALL

pytestmark = pytest.mark.slow


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("git") is None, reason="needs make and git")
def test_make_reproduce_leaves_git_status_clean(tmp_path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", "--shared", str(ROOT), str(clone)], check=True)
    venv = Path(sys.executable).parent.parent
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "REPRO_CACHE_DIR")}
    env["REPRO_CONF_DIR"] = str(clone / "conf")
    overrides = " ".join([*SMALL, "video.detection_probe=null"])
    proc = subprocess.run(
        ["make", "--no-print-directory", "-C", str(clone), "reproduce", f"VENV={venv}",
         "-o", f"{venv}/.robosuite-macros", "-o", f"{venv}/.installed", "-o", ".venv-mediapipe/.installed",
         "-o", ".cache/pianist/pianist.avi", f"REPRO_OVERRIDES={overrides}", "MULTIVERSE=tiny",
         f"MULTIVERSE_OVERRIDES={' '.join(s for s in SMALL if 'train_persons' not in s)}"],
        env=env, capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert (clone / "outputs" / "reproduce" / "paper_tables" / "results.json").is_file()
    assert (clone / "outputs" / "reports" / "paper_tables" / "index.html").is_file()
    assert (clone / "outputs" / "multiverse" / "tiny" / "multiverse.json").is_file()
    assert "Across plausible worlds" in (clone / "outputs" / "reports" / "paper_tables" / "report.md").read_text()
    status = subprocess.run(["git", "-C", str(clone), "status", "--porcelain", "--untracked-files=all"],
                            capture_output=True, text=True, check=True).stdout
    assert status == "", f"make reproduce changed the tree:\n{status}"
