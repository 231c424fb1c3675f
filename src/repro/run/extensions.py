"""The seams of a run: the data sources it can load and the optional stages a config may ask for.

The core provides the sources it can load itself (:data:`repro.data.load.CORE_SOURCES`,
looked up by :func:`repro.data.load.source_of`:
synthetic, landmarks, pose) and no optional stage. A source or stage that needs a heavy library
(video clips through a detector, the detection probe, robot tasks in simulation) is provided by
the shell, which hands an :class:`Extensions` to :func:`repro.run.pipeline.run_pipeline`; the core
never imports the shell. Adding a source is one :class:`Source`: how it loads, what identifies
its data for the stage cache, and the config sections it reads.

The one rule of which config sections a run uses (:func:`unused_sections`) is read off the same
declarations, so ``--cfg job``, a run's MLflow params and anything else that lists a run's
settings leave out the same sections.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from repro.errors import ConfigError

__all__ = ["Source", "OptionalStage", "Extensions", "config_value", "unused_sections"]


@dataclass(frozen=True)
class Source:
    """A data source (a value of ``data.source``).

    Attributes
    ----------
    load : callable
        ``load(data_cfg, seed, sections) -> LoadedData``; ``sections`` maps each name of
        :attr:`sections` to that section of the command's config.
    sections : tuple of str
        Config sections besides ``data`` that the source reads (``video`` for clips).
    input_file : bool
        ``data.path`` is a file whose content is part of the data's identity (its sha256 enters
        the data stage's cache key and the run key).
    cacheable : bool
        Whether the loaded data may be served from the stage cache: false where loading also
        measures something (a detector's time per frame) that must be measured each time.
    """

    load: Callable[[Any, int, Mapping[str, Any]], Any]
    sections: tuple[str, ...] = ()
    input_file: bool = False
    cacheable: bool = True


@dataclass(frozen=True)
class OptionalStage:
    """A stage a config switches on: ``enabled_by`` names the boolean (or path) setting that
    does, ``section`` the config section it reads, ``run`` the stage itself (its signature is
    the pipeline's: the robot stage takes ``(experiment, cfg, cache)``, the detection probe
    ``(video_cfg)``)."""

    name: str
    section: str
    enabled_by: str
    run: Callable[..., Any]


@dataclass(frozen=True)
class Extensions:
    """What a caller adds to the core's sources and stages (none by default)."""

    sources: Mapping[str, Source] = field(default_factory=dict)
    stages: tuple[OptionalStage, ...] = ()

    def stage(self, name: str) -> OptionalStage | None:
        return next((s for s in self.stages if s.name == name), None)

    def check(self, cfg: Any) -> None:
        """Refuse, before any work, a config that asks for an optional stage nobody provided
        (a source nobody provided: :func:`repro.data.load.source_of`)."""
        for key, name in _OPTIONAL_SWITCHES:
            if config_value(cfg, key) and self.stage(name) is None:
                raise ConfigError(f"{key} asks for the {name} stage, which the repro command provides and this "
                                  f"caller did not (run it through `repro run`, or pass its extensions)")

    def sections(self) -> tuple[str, ...]:
        """Every config section that only a source or an optional stage reads, in order."""
        names = [s for src in self.sources.values() for s in src.sections] + [s.section for s in self.stages]
        return tuple(dict.fromkeys(names))


_OPTIONAL_SWITCHES = (("robot.enabled", "robot"), ("video.detection_probe", "detection_probe"))
"""The settings that switch on an optional stage (its name): the core checks them even with no
extensions given, so a core-only caller is refused instead of silently skipping the stage."""


def config_value(cfg: Any, key: str) -> Any:
    """``cfg``'s dotted ``key`` for a dataclass, a DictConfig or a plain dict (None if absent)."""
    node = cfg
    for part in key.split("."):
        if node is None:
            return None
        node = node.get(part) if isinstance(node, Mapping) else getattr(node, part, None)
    return getattr(node, "value", node)  # an Enum member's value


def _source_name(cfg: Any) -> str:
    return str(config_value(cfg, "data.source"))


def unused_sections(cfg: Any, extensions: Extensions) -> tuple[str, ...]:
    """Sections of a run config (dataclass, DictConfig or dict) that the run never reads: those
    only a source or an optional stage reads, when that source is not the run's and that stage
    is off."""
    used = set(extensions.sources[s].sections) if (s := _source_name(cfg)) in extensions.sources else set()
    used |= {st.section for st in extensions.stages if config_value(cfg, st.enabled_by)}
    return tuple(s for s in extensions.sections() if s not in used and config_value(cfg, s) is not None)
