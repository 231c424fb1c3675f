"""How the verdicts move when one interpretation is read the other way: ``sensitivity.json``.

``python -m repro.app.sensitivity RUN_DIR`` takes a finished run (its ``.hydra/overrides.yaml``),
and for every interpretation in ``paper.interpretations`` with ``alternative_overrides`` reruns
the same protocol -- same seeds, same replicates -- with those overrides added (tracking, notes,
the robot and the detection probe off: none of them changes a verdict of the alternatives), then
writes ``RUN_DIR/sensitivity.json``: per interpretation the overrides, every claim's verdict under
them and the claims whose verdict differs from the run's own. The report shows it beside each
interpretation. Nothing is estimated: each entry is a measured rerun.

This is a shell module (it composes configs with Hydra); the core never imports it.
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from repro.store.atomic import write_json_atomic
from repro.store.cache import StageCache
from repro.claims import EVIDENCE
from repro.config import register
from repro.errors import ReproError
from repro.run.manifest import SENSITIVITY_FILE
from repro.paths import conf_dir
from repro.app.extensions import EXTENSIONS
from repro.run.pipeline import run_pipeline

__all__ = ["SENSITIVITY_FILE", "OFF_FOR_SENSITIVITY", "measure_sensitivity", "changed_verdicts"]

log = logging.getLogger("repro.app.sensitivity")

OFF_FOR_SENSITIVITY = ("tracking=none", "notes.enabled=false", "robot.enabled=false", "video.detection_probe=null")
"""Stages that change no verdict of an alternative reading and cost time: switched off."""


def changed_verdicts(base: list[dict[str, Any]], other: list[dict[str, Any]]) -> list[dict[str, str]]:
    """Measured claims whose verdict differs between two verdict lists (matched by id); a claim
    the rerun did not measure (its stage is off: ``check == "not measured"``) is no change."""
    by_id = {c["id"]: c for c in other}
    out = []
    for c in base:
        o = by_id.get(c["id"])
        if o is None or c.get("class") != EVIDENCE or o.get("check") == "not measured":
            continue
        if o["verdict"] != c["verdict"]:
            out.append({"id": c["id"], "from": c["verdict"], "to": o["verdict"]})
    return out


def _run_overrides(run_dir: Path) -> list[str]:
    path = run_dir / ".hydra" / "overrides.yaml"
    if not path.is_file():
        raise ReproError(f"{run_dir}: no .hydra/overrides.yaml (not a directory written by `repro run`)")
    return [str(o) for o in (yaml.safe_load(path.read_text()) or [])]


def measure_sensitivity(run_dir: Path, *, only: list[str] | None = None) -> dict[str, Any]:
    """Rerun ``run_dir``'s protocol under each interpretation's alternative; write and return
    ``sensitivity.json``'s content.

    Each rerun reads and fills the run's own stage cache (``cache`` as the run recorded it), so
    readings that change only the features or the model reuse the run's dataset; each entry's
    ``cache_hits`` records which stages came from the cache.
    """
    results = json.loads((run_dir / "results.json").read_text())
    base = _run_overrides(run_dir)
    register()
    entries = {}
    items = [i for i in results["config"]["paper"].get("interpretations") or [] if i.get("alternative_overrides")]
    for n, item in enumerate(i for i in items if not only or i["id"] in only):
        overrides = [o for o in base if not o.startswith("hydra.")] + list(OFF_FOR_SENSITIVITY) + list(
            item["alternative_overrides"])
        GlobalHydra.instance().clear()
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = OmegaConf.to_object(compose(config_name="run", overrides=overrides))
        t = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            # the run's own cache: alternatives that change only features or the model reuse
            # the dataset (and each other's features) instead of regenerating it per reading
            alt = run_pipeline(cfg, Path(tmp) / "run", cache=StageCache.from_config(cfg.cache), extensions=EXTENSIONS)
        entries[item["id"]] = {
            "overrides": list(item["alternative_overrides"]),
            "seconds": round(time.perf_counter() - t, 1),
            "n_replicates": len(alt.get("replicates") or [None]),
            "verdicts": {c["id"]: c["verdict"] for c in alt["claims"]},
            "not_rerun": [c["id"] for c in alt["claims"] if c.get("check") == "not measured"],
            "changed": changed_verdicts(results["claims"], alt["claims"]),
            "cache_hits": {stage: bool(rec["hit"]) for stage, rec in (alt.get("cache") or {}).items()},
        }
        log.info("sensitivity %d/%d %s: %d measured verdict(s) change", n + 1, len(items), item["id"],
                 len(entries[item["id"]]["changed"]))
    out = {"run_key": results.get("run_key"), "base_overrides": base, "interpretations": entries}
    write_json_atomic(out, run_dir / SENSITIVITY_FILE)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--only", nargs="*", help="interpretation ids (default: every one with alternative_overrides)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    logging.getLogger("repro.run.pipeline").setLevel(logging.WARNING)
    try:
        out = measure_sensitivity(args.run_dir, only=args.only)
    except ReproError as exc:
        print(f"repro.app.sensitivity: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.run_dir / SENSITIVITY_FILE} ({len(out['interpretations'])} interpretations)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
