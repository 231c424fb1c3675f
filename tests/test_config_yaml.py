"""One source of defaults: the schema dataclasses hold every default and ``conf/`` YAML files only
what differs. Every option of every config group (and each command's primary config) is
composed with Hydra and read against its schema: each key exists, and none repeats the default."""
from __future__ import annotations

import dataclasses
from enum import Enum
from pathlib import Path
from typing import Any, Iterator

import pytest
import yaml

from conftest import CONF
from repro import config as schemas
from repro.app.cli_help import COMMAND_SCHEMAS

NOT_SCHEMA_GROUPS = ("hydra", "experiment", "paper", "multiverse")
"""Hydra's own settings; experiment presets (their point is to set values, repeated or not) and
the paper's claims (data, not settings); multirun grids."""
WRITTEN_PRESETS = ("data/paper_calibrated.yaml", "data/realistic.yaml")
"""Written by ``repro calibrate`` with every value it set: its keys are checked, not its repeats."""

PRIMARY = {config_name: getattr(schemas, schema) for config_name, schema in COMMAND_SCHEMAS.values()}


def _options() -> list[tuple[str, Path]]:
    return [(d.name, f) for d in sorted(CONF.iterdir()) if d.is_dir() and d.name not in NOT_SCHEMA_GROUPS
            for f in sorted(d.glob("*.yaml"))]


def _leaves(node: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    for key, value in node.items():
        if key == "defaults" and not prefix or key == "hydra" and not prefix:
            continue
        path = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            yield from _leaves(value, f"{path}.")
        else:
            yield path, value


def _default(schema: Any, path: str) -> Any:
    """The default the schema declares at ``path`` (what Hydra composes from, before a command's
    ``__post_init__`` resolves seeds); KeyError naming the first part the schema lacks."""
    node = schema
    for part in path.split("."):
        if isinstance(node, dict) and part in node:  # a mapping field (robot.max_steps)
            node = node[part]
            continue
        fields = {f.name: f for f in dataclasses.fields(node)} if dataclasses.is_dataclass(node) else {}
        if part not in fields:
            raise KeyError(f"{path}: no field {part!r} in the schema")
        f = fields[part]
        if not isinstance(node, type):  # an instance a factory built: its values are the defaults
            node = getattr(node, part)
        else:
            node = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    return node


def _plain(value: Any) -> Any:
    if isinstance(value, Enum):
        return value.value
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    return value


def _repeats(schema: Any, body: dict) -> list[str]:
    return [f"{key}: {value!r}" for key, value in _leaves(body)
            if not (isinstance(value, str) and ("${" in value or value == "???")) and _plain(_default(schema, key)) == value]


@pytest.mark.parametrize("group, path", _options(), ids=lambda v: getattr(v, "name", v))
def test_a_group_option_sets_only_what_differs_from_its_schema(group, path):
    body = yaml.safe_load(path.read_text()) or {}
    schema = _default(schemas.RunConfig if group in {f.name for f in dataclasses.fields(schemas.RunConfig)}
                      else schemas.CalibrateConfig, group)
    for key, _ in _leaves(body):
        _default(schema, key)  # every key exists
    if f"{group}/{path.name}" not in WRITTEN_PRESETS:
        assert _repeats(schema, body) == [], f"conf/{group}/{path.name} repeats the schema's defaults"


@pytest.mark.parametrize("config_name", sorted(PRIMARY))
def test_a_primary_config_sets_only_what_differs_from_its_schema(config_name):
    body = yaml.safe_load((CONF / f"{config_name}.yaml").read_text()) or {}
    schema = PRIMARY[config_name]
    for key, _ in _leaves(body):
        _default(schema, key)
    assert _repeats(schema, body) == [], f"conf/{config_name}.yaml repeats the schema's defaults"


def test_every_group_option_composes():
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    schemas.register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        for group, path in _options():
            command = "calibrate" if group not in {f.name for f in dataclasses.fields(schemas.RunConfig)} else "run"
            cfg = compose(command, [f"{group}={path.stem}"])
            assert group in cfg, (group, path.stem)


def test_the_repeat_check_sees_a_repeat():
    assert _repeats(schemas.RunConfig, {"model": {"tol": 1e-3, "n_init": 3}}) == ["model.tol: 0.001"]
    with pytest.raises(KeyError, match="covarance_type"):
        _default(schemas.RunConfig, "model.covarance_type")
