"""Hydra's side of the schemas: ConfigStore registration, the ``repro_*`` resolvers, and
:func:`as_plain` (a composed config or schema instance as JSON-ready data).

Hydra and OmegaConf are imported inside the functions, so the core can import the schemas
without loading them.
"""
from __future__ import annotations

import os
from dataclasses import asdict, is_dataclass
from enum import Enum
from typing import Any

from repro import paths
from repro.config.commands import (
    CalibrateConfig, ExtractConfig, GenerateConfig, RenderCommandConfig, RobotCommandConfig, RunConfig,
)
from repro.data.lexicon import lexicon_dir

__all__ = ["register", "register_resolvers", "as_plain"]

_registered = False


def _project_root() -> str:
    return str(paths.project_root())


def _lexicon() -> str:
    return str(lexicon_dir())


def _pid() -> int:
    return os.getpid()


def register_resolvers() -> None:
    """Add the ``repro_*`` OmegaConf resolvers (idempotent). Worker processes of a launcher
    need them too, before they resolve a job's config: :mod:`repro.app.sweep` calls this on import,
    and the launcher imports it when it unpickles the sweep callback."""
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("repro_root"):
        OmegaConf.register_new_resolver("repro_root", _project_root)
    if not OmegaConf.has_resolver("repro_pid"):
        OmegaConf.register_new_resolver("repro_pid", _pid, use_cache=True)
    if not OmegaConf.has_resolver("repro_lexicon"):
        OmegaConf.register_new_resolver("repro_lexicon", _lexicon)


def register() -> None:
    """Store the schemas in Hydra's ConfigStore and add the ``repro_*`` resolvers (idempotent).

    Resolvers: ``${repro_root:}`` the project directory (absolute, so runs started from any
    directory share one MLflow store and one cache); ``${repro_pid:}`` the process id, which
    keeps output directories of processes started in the same microsecond apart;
    ``${repro_lexicon:}`` the fetched real-hands fingerspelling lexicon
    (:func:`repro.data.lexicon.lexicon_dir`, ``make real-hands``).
    """
    global _registered
    if _registered:
        return
    from hydra.core.config_store import ConfigStore

    register_resolvers()
    cs = ConfigStore.instance()
    cs.store(name="base_run", node=RunConfig)
    cs.store(name="base_generate", node=GenerateConfig)
    cs.store(name="base_render", node=RenderCommandConfig)
    cs.store(name="base_extract", node=ExtractConfig)
    cs.store(name="base_robot_cmd", node=RobotCommandConfig)
    cs.store(name="base_calibrate", node=CalibrateConfig)
    _registered = True


def as_plain(obj: Any) -> Any:
    """A JSON-ready copy of a config dataclass / DictConfig (enums as their values)."""
    if is_dataclass(obj) and not isinstance(obj, type):
        obj = asdict(obj)
    if isinstance(obj, dict):
        return {k: as_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [as_plain(v) for v in obj]
    if isinstance(obj, Enum):
        return obj.value
    return obj
