"""One default per estimator parameter: GestureGMMClassifier(), the config schema and `repro run`
build the same model."""
from __future__ import annotations

import ast
import re
from dataclasses import fields
from enum import Enum

from repro import GestureGMMClassifier
from repro.config import ModelConfig, VotingConfig
from repro.model.defaults import GMM_DEFAULTS

from conftest import compose

NOT_IN_MODEL_SCHEMA = {"voting": (VotingConfig, "rule")}
"""Estimator parameters that ModelConfig lacks, and the schema field that holds each instead."""


def _plain(value):
    return value.value if isinstance(value, Enum) else value


def _schema_default(name: str):
    cls, field = NOT_IN_MODEL_SCHEMA.get(name, (ModelConfig, name))
    return _plain(getattr(cls(), field))


def test_every_estimator_default_is_the_config_schemas():
    params = GestureGMMClassifier().get_params()
    schema = {f.name for f in fields(ModelConfig)}
    assert sorted(set(params) - schema) == sorted(NOT_IN_MODEL_SCHEMA)  # listed, not silently skipped
    assert schema <= set(params)  # every model.* key is passed to the estimator unchanged
    for name, value in params.items():
        expected = _schema_default(name)
        assert value == expected and type(value) is type(expected), (name, value, expected)
        assert getattr(GMM_DEFAULTS, name) == value, name
    assert params["n_init"] == 10  # the reproduction's EM starts (interpretation em_restarts)


def test_repro_run_builds_the_estimator_the_api_builds():
    from repro.run.experiment import build_classifier

    cfg = compose("run", [])  # conf/model/gmm.yaml and conf/voting/majority.yaml on top of the schema
    built = build_classifier(cfg, n_gestures=len(cfg.data.gestures)).get_params()
    api = GestureGMMClassifier(n_components=len(cfg.data.gestures), random_state=cfg.seed).get_params()
    assert built == api


def test_the_docstring_states_the_defaults_the_signature_has():
    doc = GestureGMMClassifier.__doc__
    stated = dict(re.findall(r"^    (\w+) : .*, default=(.+)$", doc, flags=re.M))
    params = GestureGMMClassifier().get_params()
    assert set(stated) == set(params)
    assert {k: ast.literal_eval(v) for k, v in stated.items()} == params
