"""The data stage: a :class:`~repro.config.DataConfig` -> a validated :class:`LandmarkSet`.

Synthetic data is generated in memory; imported tables are read and validated. ``repro
generate`` writes a generated dataset as a landmark table plus ``manifest.json``.
"""
from __future__ import annotations

import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from repro import __version__
from repro.bounds import check_values
from repro.store.atomic import write_json_atomic
from repro.store.cache import file_sha256
from repro.config import DataConfig, DataSource, GenerateConfig, as_plain
from repro.data.pose import read_pose
from repro.data.table import LandmarkSet, read_table, write_table
from repro.data.validate import person_disjoint_split, validate
from repro.errors import ConfigError
from repro.run.extensions import Extensions, Source
from repro.synth.generate import generate, plan_videos

__all__ = ["LoadedData", "CORE_SOURCES", "source_of", "load_landmarks", "write_generated", "manifest_of", "write_json_atomic"]


@dataclass
class LoadedData:
    """What the data stage hands on.

    Attributes
    ----------
    data : LandmarkSet
    warnings : list of str
        Non-fatal problems, copied into results.json.
    metrics : dict of str to float
        Measurements made while loading (e.g. a video backend's detection time per frame);
        merged into results.json ``metrics``.
    """

    data: LandmarkSet
    warnings: list[str] = field(default_factory=list)
    metrics: dict[str, float] = field(default_factory=dict)


@contextmanager
def _progress_bar(total: int, what: str, *, threshold: int = 5000):
    """A tqdm bar on stderr for long work (more than ``threshold`` items), else a no-op."""
    if total < threshold:
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=what, unit="video", file=sys.stderr, mininterval=1.0) as bar:
        yield bar.update


def load_landmarks(cfg: DataConfig, *, seed: int, sections: Mapping[str, Any] | None = None,
                   extensions: Extensions | None = None) -> LoadedData:
    """Generate or import the landmarks ``cfg`` describes.

    Parameters
    ----------
    cfg : DataConfig
    seed : int
    sections : mapping, optional
        The command's config sections the source reads (:attr:`repro.run.extensions.Source.sections`:
        ``{"video": VideoConfig}`` for clips); a missing one is its schema's default.
    extensions : Extensions, optional
        Sources besides the core's (:data:`CORE_SOURCES`), e.g. the shell's video clips.
    """
    check_values(cfg, "data.")  # the bounds beside each field, for direct callers (a composed config was checked)
    source = source_of(cfg.source.value, extensions)
    given = dict(sections or {})
    loaded = source.load(cfg, seed, {name: given.get(name) for name in source.sections})
    warnings = validate(loaded.data, gestures=cfg.gestures, min_valid_frames=cfg.min_valid_frames)
    return LoadedData(loaded.data, loaded.warnings + warnings, loaded.metrics)


def _load_synthetic(cfg: DataConfig, seed: int, sections: Mapping[str, Any]) -> LoadedData:
    cfg.synth.validate(cfg.gestures, prefix="data.synth")
    n_videos = len(plan_videos(cfg.synth, cfg.gestures))
    with _progress_bar(n_videos, "generating videos") as bar:
        return LoadedData(generate(cfg.synth, seed=seed, gestures=cfg.gestures, workers=cfg.workers, progress=bar))


def _load_table(cfg: DataConfig, seed: int, sections: Mapping[str, Any]) -> LoadedData:
    if not cfg.path:
        raise ConfigError("data=landmarks needs data.path=FILE (a .csv, .csv.gz or .parquet table)")
    return LoadedData(read_table(
        cfg.path,
        gestures=cfg.gestures,
        min_valid_frames=cfg.min_valid_frames,
        max_frames=cfg.max_frames,
        max_frame_ratio=cfg.max_frame_ratio,
        fps=cfg.fps,
        test_person_fraction=cfg.test_person_fraction,
        split_seed=seed,
    ))


def _load_pose(cfg: DataConfig, seed: int, sections: Mapping[str, Any]) -> LoadedData:
    """``.pose`` clips (:func:`~repro.data.pose.read_pose`, letters = ``cfg.gestures``) with the
    table import's seeded person-disjoint split (person = sign language)."""
    if not cfg.path:
        raise ConfigError("data=pose needs data.path=DIR_OR_FILE (a .pose file or a directory of them)")
    data = read_pose(
        cfg.path, hand=cfg.hand, languages=cfg.languages, letters=cfg.gestures,
        min_valid_frames=cfg.min_valid_frames, skip_missing_hand=cfg.skip_missing_hand,
    )
    meta = data.meta.copy()
    meta["split"] = person_disjoint_split(meta, cfg.test_person_fraction, seed, data.source)
    return LoadedData(LandmarkSet(data.landmarks, meta, fps=data.fps, source=data.source))


CORE_SOURCES: dict[str, Source] = {
    "synthetic": Source(_load_synthetic),
    "landmarks": Source(_load_table, input_file=True),
    # a directory of clips has no one file to hash: loaded afresh each run
    "pose": Source(_load_pose, cacheable=False),
}
"""The sources the core loads itself; ``video`` comes from the shell (:mod:`repro.run.extensions`)."""


def source_of(name: str, extensions: Extensions | None = None) -> Source:
    """The source of ``data.source=name``: the caller's, else the core's."""
    found = (extensions or Extensions()).sources.get(name) or CORE_SOURCES.get(name)
    if found is None:
        raise ConfigError(f"data.source={name} is loaded by a stage of the repro command, which this caller did "
                          f"not provide (run it through `repro run`, or pass its extensions)")
    return found


def manifest_of(data: LandmarkSet, settings: GenerateConfig, table: Path) -> dict:
    meta = data.meta
    counts = {
        split: {g: int(n) for g, n in group.groupby("gesture").size().items()}
        for split, group in meta.groupby("split")
    }
    return {
        "repro_version": __version__,
        "seed": settings.seed,
        "gestures": list(settings.data.gestures),
        "generator": as_plain(settings.data.synth),
        "n_videos": data.n_videos,
        "n_frames": data.n_frames,
        "fps": data.fps,
        "counts": counts,
        "persons": {split: int(g["person_id"].nunique()) for split, g in meta.groupby("split")},
        "table": table.name,
        "dataset_sha256": data.sha256(),
        "file_sha256": file_sha256(table),
        "coordinates": "camera frame, metres: x right, y down, z away from the camera",
    }


def write_generated(settings: GenerateConfig, out_dir: Path) -> dict:
    """Generate the dataset of ``settings`` and write ``landmarks.<fmt>`` + ``manifest.json``.

    The manifest is written last: a directory with a manifest holds a complete dataset.
    """
    if settings.data.source != DataSource.synthetic:
        raise ConfigError("repro generate needs data=synthetic (it writes generated data)")
    fmt = settings.output.table_format  # one of TABLE_FORMATS (repro.config.validation checked it)
    data = load_landmarks(settings.data, seed=settings.seed).data
    out_dir.mkdir(parents=True, exist_ok=True)
    table = write_table(data, out_dir / f"landmarks.{fmt}")
    manifest = manifest_of(data, settings, table)
    write_json_atomic(manifest, out_dir / "manifest.json")
    return manifest
