"""Every config value checked before any work, by one walk over the schema.

The schema (:mod:`repro.config`) fixes keys, types and the choices of its ``Enum`` fields when
Hydra composes a config; what a type cannot say is declared beside the field
(:func:`repro.bounds.bounded`: bounds of a number, options of a plain string). The model
group's rules are the estimator's own ``_parameter_constraints``. :func:`validate_config` walks
a composed config and refuses, in one :class:`~repro.errors.ConfigError` line naming the key:

* a key the schema does not have (``+model.foo=1``; Hydra's ``+`` adds keys past the schema);
* a non-finite number in any numeric field, bounds declared or not (``nan``, ``inf``);
* a number outside its field's bounds, a string outside its field's options;
* what spans several fields (the synthetic generator's and the video group's own ``validate``,
  the replicate seeds of :func:`repro.run.replicates.replicate_seeds`, what a synthetic dataset
  can hold against what the stages ask of it);
* a run whose estimated memory or work exceeds its budget (:mod:`repro.config.budget`).

The shell calls it right after composition, before a directory or file is written
(:mod:`repro.app.config_check`).
"""
from __future__ import annotations

import dataclasses
import difflib
from typing import Any, Iterable, Iterator

from repro.config.budget import check_budget
from repro.bounds import SEED_MAX, check_values, numeric_fields
from repro.errors import ConfigError

__all__ = ["SEED_MAX", "numeric_fields", "unknown_keys", "check_keys", "check_values", "check_cross_field", "validate_config"]


# --------------------------------------------------------------------------- keys


def unknown_keys(obj: Any, keys: Iterable[str], extra: Iterable[str] = ()) -> Iterator[tuple[str, list[str]]]:
    """Dotted ``keys`` (those a command line added with ``+key=value``) that the schema instance
    ``obj`` has no field for: (the key up to its first part the schema lacks, the valid names
    there). ``extra``:
    top-level keys that are flags of the invocation, not of the schema. Below a field that is
    not a dataclass (a dict, a list, a value) the schema says nothing more."""
    extra = set(extra)
    for key in keys:
        if key in extra:
            continue
        node = obj
        parts = key.split(".")
        for depth, part in enumerate(parts, start=1):
            if not dataclasses.is_dataclass(node):
                break
            names = [f.name for f in dataclasses.fields(node)]
            if part not in names:
                yield ".".join(parts[:depth]), names
                break
            node = getattr(node, part)


def check_keys(obj: Any, keys: Iterable[str], extra: Iterable[str] = ()) -> None:
    """Refuse the first of ``keys`` that :func:`unknown_keys` finds, naming the nearest valid key."""
    for key, valid in unknown_keys(obj, keys, extra):
        parent, _, leaf = key.rpartition(".")
        near = difflib.get_close_matches(leaf, valid, n=1)
        hint = f"; did you mean {parent + '.' if parent else ''}{near[0]}?" if near else ""
        raise ConfigError(f"{key} is not a config key ({parent or 'the top level'} has {', '.join(valid)}){hint}")


# --------------------------------------------------------------------------- several fields


def check_cross_field(obj: Any) -> None:
    """The rules that span fields, written by the dataclasses that own them."""
    data = getattr(obj, "data", None)
    if data is not None and getattr(data.source, "value", data.source) == "synthetic":
        data.synth.validate(data.gestures, "data.synth")
        _check_synthetic_sizes(obj)
    video = getattr(obj, "video", None)
    if video is not None:
        video.validate("video")
    if getattr(obj, "eval", None) is not None:
        from repro.run.replicates import replicate_seeds  # the seed rule: range, calibration seeds

        replicate_seeds(obj)


def _check_synthetic_sizes(obj: Any) -> None:
    """What a synthetic dataset of this config can hold, against what the stages will ask of it
    (else every clip, or the fit, is refused after the data were generated): frames with a hand
    per clip (``data.min_valid_frames``), frames a landmark is seen in
    (``features.min_valid_frames``), training points for the mixture (``model.n_components``)."""
    from repro.config.budget import synthetic_videos

    data, synth = obj.data, obj.data.synth
    p_frame = min(1.0, synth.difficulty * synth.sensor.frame_dropout)
    p_landmark = min(1.0, synth.difficulty * synth.sensor.landmark_dropout)
    kept = synth.n_frames * (1.0 - p_frame)
    why = (f"data.synth.n_frames={synth.n_frames} less the dropped frames: data.synth.difficulty {synth.difficulty:g} "
           f"x sensor.frame_dropout {synth.sensor.frame_dropout:g}")
    if kept < data.min_valid_frames:
        raise ConfigError(f"data.min_valid_frames={data.min_valid_frames}: a clip keeps about {kept:.4g} frames "
                          f"with a hand ({why}); lower it or the dropout")
    features = getattr(obj, "features", None)
    seen = kept * (1.0 - p_landmark)
    if features is not None and seen < features.min_valid_frames:
        raise ConfigError(f"features.min_valid_frames={features.min_valid_frames}: a landmark is seen in about "
                          f"{seen:.4g} frames of a clip ({why}, x sensor.landmark_dropout); lower it or the dropout")
    model = getattr(obj, "model", None)
    if model is not None and model.n_components is not None:
        train = synthetic_videos(synth, len(data.gestures))["train"]
        points = train * (1 if getattr(model.granularity, "value", model.granularity) == "videos" else 21)
        if model.n_components > points:
            raise ConfigError(f"model.n_components={model.n_components} exceeds the {points} training points "
                              f"({train} training videos); lower it or add training videos")


def validate_config(settings: Any, *, added_keys: Iterable[str] = (), extra_keys: Iterable[str] = ()) -> None:
    """Check a command's config before any work; raise the first broken rule.

    Parameters
    ----------
    settings : config dataclass
        The command's schema instance (``OmegaConf.to_object`` of the composed config).
    added_keys : iterable of str
        Keys the command line added past the schema (Hydra's ``+key=value``; a config file
        cannot add one, composition refuses it), checked against the schema: turning the
        composed config into ``settings`` drops unknown ones silently.
    extra_keys : iterable of str
        Top-level keys that are invocation flags (``+overwrite``).

    Raises
    ------
    ConfigError
        One line: the key, its value, what is allowed.
    """
    if not dataclasses.is_dataclass(settings) or isinstance(settings, type):
        raise TypeError(f"validate_config needs a config dataclass instance, got {type(settings).__name__}")
    check_keys(settings, added_keys, extra_keys)
    check_values(settings)
    check_budget(settings)  # before the rules across fields: they may enumerate what it bounds (seeds)
    check_cross_field(settings)
