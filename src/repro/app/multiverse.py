"""``repro multiverse name=NAME``: every world of ``conf/multiverse/NAME.yaml`` run as one job of
``repro run -m`` (the paper protocol's replicate seeds), then ``multiverse.json`` in the sweep
directory -- the record the report's multiverse section reads.

A world is the generator's defaults (``data=synthetic``, never the calibrated preset) with the
world's knob values merged into ``data.synth`` as one dict-valued override; the worlds are the
choices of that one override in a multirun, so they run through the same sweep machinery as any
sweep: stage cache, resume in place (the sweep directory is fixed by the name), MLflow parent and
children, any Hydra launcher (``hydra/launcher=slurm``). Arguments:

* ``name=NAME`` (required): ``conf/multiverse/NAME.yaml`` (schema
  :class:`repro.config.multiverse.MultiverseConfig`);
* ``multiverse.FIELD=VALUE``: a field of that schema (``multiverse.n_worlds=8``);
* anything else is passed to ``repro run -m`` (``tracking=none``, ``hydra/launcher=slurm``,
  ``hydra.sweep.dir=DIR``, ``data.synth.n_frames=60``).

The core (design, conditioning, verdicts) is :mod:`repro.multiverse`; this module composes,
launches, reads the jobs back and writes the record.
"""
from __future__ import annotations

import json
import logging
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import yaml

from repro import paths
from repro.store.atomic import write_json_atomic
from repro.bounds import check_values
from repro.config.multiverse import MultiverseConfig
from repro.errors import ConfigError, ReproError
from repro.run.file_names import MULTIVERSE_FILE
from repro.run.manifest import JOB_FILE, RESULTS_FILE
from repro.multiverse.design import Knob, design, knobs_of
from repro.multiverse.verdicts import RULE_TEXT, ROBUST_SHARE, TREE_DEPTH, judge_multiverse

__all__ = ["MULTIVERSE_FILE", "SWEEP_PREFIX", "load_multiverse", "world_synth", "synth_override", "multiverse_main",
           "aggregate"]

log = logging.getLogger("repro.app.multiverse")

SWEEP_PREFIX = "multiverse-"
"""Sweep name of multiverse NAME: ``multirun/multiverse-NAME`` (a rerun resumes there)."""
_KEY = "data.synth"


# --------------------------------------------------------------------------- config


def multiverse_dir() -> Path:
    return paths.conf_dir() / "multiverse"


def load_multiverse(name: str, overrides: Sequence[str] = ()) -> MultiverseConfig:
    """``conf/multiverse/<name>.yaml`` over the schema's defaults, with ``multiverse.*`` overrides;
    every error one line naming the file or field."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    chain, path = [], multiverse_dir() / f"{name}.yaml"
    while True:  # `defaults: OTHER` in a file: OTHER's fields first, this file's over them
        if not path.is_file():
            known = sorted(p.stem for p in multiverse_dir().glob("*.yaml"))
            raise ConfigError(f"{'name=' + name if not chain else chain[-1][0]}: no {path}; expected one of {known}")
        try:
            body = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
        if not isinstance(body, dict):
            raise ConfigError(f"{path}: expected a mapping of MultiverseConfig fields, got {type(body).__name__}")
        parent = body.pop("defaults", None)
        chain.append((path, body))
        if parent is None:
            break
        if not isinstance(parent, str) or len(chain) > 8:
            raise ConfigError(f"{path}: defaults: expected the name of another conf/multiverse file, got {parent!r}")
        path = multiverse_dir() / f"{parent}.yaml"
    path = chain[0][0]
    try:
        base = OmegaConf.structured(MultiverseConfig)
        merged = OmegaConf.merge(base, *[b for _, b in reversed(chain)])
    except OmegaConfBaseException as exc:
        where = getattr(exc, "full_key", None) or ""
        raise ConfigError(f"{path}{': ' + where if where else ''}: {str(exc).splitlines()[0]}") from None
    for o in overrides:
        key, value = o.split("=", 1)
        try:
            OmegaConf.update(merged, key.split(".", 1)[1], yaml.safe_load(value) if value else None, merge=True)
        except (OmegaConfBaseException, yaml.YAMLError) as exc:
            raise ConfigError(f"{key}: {str(exc).splitlines()[0]}") from None
    try:
        cfg = OmegaConf.to_object(merged)
    except OmegaConfBaseException as exc:
        where = getattr(exc, "full_key", None) or ""
        raise ConfigError(f"{path}{': ' + where if where else ''}: {str(exc).splitlines()[0]}") from None
    cfg.name = cfg.name or name
    check_values(cfg, "multiverse.")
    return cfg


# --------------------------------------------------------------------------- worlds -> overrides


def _g(x: float) -> float:
    return float(f"{x:.6g}")


def world_synth(knobs: Sequence[Knob], values: dict[str, float]) -> dict[str, Any]:
    """The ``data.synth`` mapping of one world, knobs applied in their order (``variability``
    first scales every person spread; a ``scale`` knob then multiplies its target's default or the
    value an earlier knob set). Checked against the generator's schema: an unknown path is a
    :class:`ConfigError` naming it."""
    from repro.app.calibrate_preset import variability_overrides  # the one definition of the variability scale
    from repro.realism.calibration import apply_overrides
    from repro.synth.generate import GeneratorConfig

    out: dict[str, Any] = {}
    defaults = GeneratorConfig()
    for k in knobs:
        v = values[k.name]
        if k.target == "variability":
            _merge(out, {"persons": variability_overrides(v)})
            continue
        parts = k.target.split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        current = node.get(parts[-1], _default_at(defaults, parts, k))
        if k.scale:
            if isinstance(current, dict):
                node[parts[-1]] = {"low": _g(current["low"] * v), "high": _g(current["high"] * v)}
            else:
                node[parts[-1]] = _g(current * v)
        else:
            node[parts[-1]] = int(v) if k.integer else _g(v)
    apply_overrides(defaults, out, prefix=_KEY)  # unknown keys: one line naming them
    return out


def _default_at(cfg: Any, parts: Sequence[str], knob: Knob) -> Any:
    import dataclasses

    node = cfg
    for i, p in enumerate(parts):
        if not dataclasses.is_dataclass(node) or not hasattr(node, p):
            raise ConfigError(f"multiverse knob '{knob.name}': target {_KEY}.{'.'.join(parts[:i + 1])} is not a "
                              "generator setting")
        node = getattr(node, p)
    if dataclasses.is_dataclass(node):
        if knob.scale and {f.name for f in dataclasses.fields(node)} == {"low", "high"}:
            return {"low": node.low, "high": node.high}
        raise ConfigError(f"multiverse knob '{knob.name}': target {_KEY}.{'.'.join(parts)} is a group, not a value "
                          "(scale: true multiplies a low/high range)")
    return node


def _merge(into: dict, other: dict) -> None:
    for key, value in other.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value


def _hydra_value(v: Any) -> str:
    if isinstance(v, dict):
        return "{" + ",".join(f"{k}:{_hydra_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    raise ConfigError(f"multiverse: cannot write {v!r} as an override value")


def synth_override(synth: dict[str, Any]) -> str:
    """One world's ``data.synth`` as a Hydra dict value (the same string is matched back)."""
    return _hydra_value(synth)


# --------------------------------------------------------------------------- screening


def screen(cfg: MultiverseConfig, knobs: Sequence[Knob], worlds: list[dict[str, float]],
           synths: list[dict[str, Any]]) -> dict[str, Any]:
    """Realism distance of every world to the real hand sequences, when they are fetched."""
    if not cfg.screen.enabled:
        return {"status": "off", "reason": "screen.enabled=false"}
    from repro.realism.calibration import apply_overrides
    from repro.realism.distance import MATCHED, objective, real_spreads, synthetic_statistics
    from repro.realism.evidence import real_lexicon_statistics
    from repro.synth.generate import GeneratorConfig

    real, info = real_lexicon_statistics(None, hand="right")
    if real is None:
        return {"status": "not screened", "reason": f"real hands not available: {info.get('missing')} (make real-hands)"}
    factors = list(info.get("time_factors", {}).values()) or None
    spreads = real_spreads(real, MATCHED)
    started = time.perf_counter()
    distances = []
    for synth in synths:
        gen = apply_overrides(GeneratorConfig(), synth, prefix=_KEY)
        s = synthetic_statistics(gen, seed=cfg.screen.seed, videos_per_gesture=cfg.screen.videos_per_gesture,
                                 time_factors=factors)
        distances.append(round(objective(real, s, spreads=spreads), 6))
    default = synthetic_statistics(GeneratorConfig(), seed=cfg.screen.seed,
                                   videos_per_gesture=cfg.screen.videos_per_gesture, time_factors=factors)
    return {"status": "screened", "max_distance": cfg.screen.max_distance, "distances": distances,
            "default_distance": round(objective(real, default, spreads=spreads), 6),
            "statistics": list(MATCHED), "real": {"clips": info.get("clips"), "languages": info.get("languages")},
            "videos_per_gesture": cfg.screen.videos_per_gesture, "seed": cfg.screen.seed,
            "seconds": round(time.perf_counter() - started, 1)}


# --------------------------------------------------------------------------- reading the jobs back


def _job_dirs(sweep_dir: Path) -> dict[str, Path]:
    """``data.synth`` override string -> job directory (the last job of a string wins)."""
    out: dict[str, Path] = {}
    for d in sorted((p for p in sweep_dir.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name)):
        f = d / ".hydra" / "overrides.yaml"
        if not f.is_file():
            continue
        for o in yaml.safe_load(f.read_text()) or []:
            if str(o).startswith(_KEY + "="):
                out[str(o)[len(_KEY) + 1:]] = d
    return out


def aggregate(cfg: MultiverseConfig, sweep_dir: Path, *, knobs: Sequence[Knob], worlds: list[dict[str, float]],
              synths: list[dict[str, Any]], screening: dict[str, Any], wall_s: float | None) -> dict[str, Any]:
    """Read every world's job back and write ``multiverse.json`` (the record) into ``sweep_dir``."""
    jobs = _job_dirs(sweep_dir) if sweep_dir.is_dir() else {}
    specs, entries, seconds = None, [], []
    for i, (values, synth) in enumerate(zip(worlds, synths)):
        entry: dict[str, Any] = {"index": i, "knobs": values, "synth": synth}
        if screening.get("status") == "screened":
            dist = screening["distances"][i]
            entry["screen"] = {"distance": dist, "max_distance": screening["max_distance"]}
            if dist > screening["max_distance"]:
                entry["status"] = "screened out"
                entries.append(entry)
                continue
        text = synth_override(synth)
        d = jobs.get(text)
        if d is None:
            entry["status"] = "not run"
        elif not (d / RESULTS_FILE).is_file():
            job = _read(d / JOB_FILE) or {}
            entry.update(status="failed", run_dir=str(d), error=job.get("error") or "no results.json")
        else:
            results = _read(d / RESULTS_FILE)
            entry.update(status="run", run_dir=str(d),
                         replicates=[r["metrics"] for r in results.get("replicates") or []])
            specs = specs or results["config"]["paper"]["claims"]
            job = _read(d / JOB_FILE) or {}
            if job.get("duration_s") and not any((job.get("cache") or {}).values()):
                seconds.append(float(job["duration_s"]) / max(1, len(entry["replicates"])))
        entries.append(entry)
    if specs is None:
        raise ReproError(f"multiverse '{cfg.name}': no world has results in {sweep_dir}; see its summary.csv")
    body = judge_multiverse(specs, entries, [k.name for k in knobs])
    for w, e in zip(body["worlds"], entries):
        w["synth"] = e["synth"]
    cost = {"seconds_per_world_cell_median": _median(seconds), "cells_timed": len(seconds),
            "note": "job wall time / replicate seeds of worlds computed in this sweep (cache hits not timed)"}
    if wall_s is not None:
        cost["sweep_wall_s"] = round(wall_s, 1)
    record = {
        "name": cfg.name,
        "rule": RULE_TEXT.format(design=cfg.design.value, alpha=body["conditioning"]["alpha"], robust=ROBUST_SHARE,
                                 depth=TREE_DEPTH),
        "design": {"method": cfg.design.value, "seed": cfg.design_seed, "n_worlds": cfg.n_worlds,
                   "n_seeds": cfg.n_seeds, "first_seed": cfg.seed,
                   "knobs": [{"name": k.name, "target": k.target, "low": k.low, "high": k.high, "integer": k.integer,
                              "scale": k.scale, "why": s.why} for k, s in zip(knobs, cfg.knobs)],
                   "run_overrides": list(cfg.run_overrides)},
        "screening": {k: v for k, v in screening.items() if k != "distances"},
        "cost": cost,
        **body,
    }
    write_json_atomic(record, sweep_dir / MULTIVERSE_FILE)
    return record


def _median(xs: list[float]) -> float | None:
    if not xs:
        return None
    s = sorted(xs)
    m = len(s) // 2
    return round(s[m] if len(s) % 2 else (s[m - 1] + s[m]) / 2, 3)


def _read(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


# --------------------------------------------------------------------------- the command


def _split_args(argv: Sequence[str]) -> tuple[str, list[str], list[str]]:
    name, mine, rest = None, [], []
    for a in argv:
        if a.startswith("name="):
            name = a.split("=", 1)[1]
        elif a.startswith("multiverse."):
            if "=" not in a:
                raise ConfigError(f"{a}: expected multiverse.FIELD=VALUE")
            mine.append(a)
        else:
            rest.append(a)
    if not name:
        known = sorted(p.stem for p in multiverse_dir().glob("*.yaml"))
        raise ConfigError(f"repro multiverse needs name=NAME (conf/multiverse/NAME.yaml); expected one of {known}")
    return name, mine, rest


def sweep_dir_of(name: str, rest: Sequence[str]) -> Path:
    for a in rest:
        if a.startswith("hydra.sweep.dir="):
            return Path(a.split("=", 1)[1].strip("'\"")).resolve()
    return (Path(paths.MULTIRUN_DIR) / f"{SWEEP_PREFIX}{name}").resolve()


def multiverse_main(argv: Sequence[str]) -> int:
    """``repro multiverse name=NAME [multiverse.FIELD=VALUE ...] [repro run overrides ...]``."""
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    try:
        name, mine, rest = _split_args(argv)
        cfg = load_multiverse(name, mine)
        knobs = knobs_of(cfg)
        worlds = design(knobs, cfg.n_worlds, method=cfg.design, seed=cfg.design_seed)
        synths = [world_synth(knobs, w) for w in worlds]
    except ReproError as exc:
        print(f"repro multiverse: error: {exc}", file=sys.stderr)
        return 2
    if cfg.screen.enabled:
        log.info("multiverse %s: realism screening of %d worlds ...", name, len(worlds))
    screening = screen(cfg, knobs, worlds, synths)
    keep = [i for i in range(len(worlds)) if screening.get("status") != "screened"
            or screening["distances"][i] <= screening["max_distance"]]
    log.info("multiverse %s: %d worlds (%s design, seed %d), %d to run x %d seeds; screening: %s", name, len(worlds),
             cfg.design.value, cfg.design_seed, len(keep), cfg.n_seeds,
             screening.get("reason") or f"{len(worlds) - len(keep)} screened out")
    sweep_dir = sweep_dir_of(name, rest)
    if not keep:
        print(f"repro multiverse: every world was screened out (realism distance > {cfg.screen.max_distance})",
              file=sys.stderr)
        return 1
    args = ["run", "-m", *cfg.run_overrides, f"seed={cfg.seed}", f"eval.n_seeds={cfg.n_seeds}",
            f"sweep.name={SWEEP_PREFIX}{name}",
            f"{_KEY}=" + ",".join(synth_override(synths[i]) for i in keep)]
    if not any(a.startswith("hydra.sweep.dir=") for a in rest):
        args.append(f"hydra.sweep.dir={sweep_dir}")
    args += rest
    started = time.perf_counter()
    # its own process: the sweep is exactly `repro run -m ...` (Hydra's state, logging, exit code)
    code = subprocess.run([sys.executable, "-c", "import sys; from repro.app.cli import main; sys.exit(main())",
                           *args]).returncode
    wall = time.perf_counter() - started
    if code not in (0, 1):  # refused (2) or interrupted (130): nothing to aggregate
        return code
    try:
        record = aggregate(cfg, sweep_dir, knobs=knobs, worlds=worlds, synths=synths, screening=screening, wall_s=wall)
    except ReproError as exc:
        print(f"repro multiverse: error: {exc}", file=sys.stderr)
        return 1
    c = record["counts"]
    print(f"repro multiverse: {c['accepted']} of {c['run']} worlds accepted ({c['screened_out']} screened out, "
          f"{c['failed']} failed) -> {sweep_dir / MULTIVERSE_FILE} ({wall:.0f} s)", file=sys.stderr)
    print(sweep_dir / MULTIVERSE_FILE)
    return code
