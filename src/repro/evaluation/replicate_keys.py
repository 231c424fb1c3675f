"""Which overrides of a sweep are replicates.

The overrides that repeat an experiment (seeds by default, any key the user declares, e.g.
``data.path`` for a set of recordings) are what distributions run over; every other override
names a group. One rule for the sweep summary, the report and the claims.
"""
from __future__ import annotations

from fnmatch import fnmatchcase
from typing import Iterable

from repro.config.stages import DEFAULT_REPLICATE_KEYS  # the sweep schema's default

__all__ = ["parse_override", "normalise_overrides", "is_replicate_key", "split_replicates"]


def parse_override(text: str) -> tuple[str, str]:
    """``'a.b=c'`` -> ``('a.b', 'c')``; Hydra's ``+``/``++``/``~`` prefixes are dropped from the
    key; an override without ``=`` (``~key``) has value ``''``."""
    key, _, value = str(text).partition("=")
    return key.strip().lstrip("+~"), value.strip()


def normalise_overrides(overrides: str | Iterable[str]) -> tuple[str, ...]:
    """An override list (a sequence, or text: ``"a=1 b=2"``) as a sorted tuple of ``key=value``."""
    items = str(overrides).split() if isinstance(overrides, str) else [str(o) for o in overrides]
    return tuple(sorted(o.strip() for o in items if o.strip() and "=" in o))


def is_replicate_key(key: str, replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS) -> bool:
    """Whether an override key repeats the experiment (matches one of ``replicate_keys``)."""
    key = parse_override(key)[0] if "=" in key else key.lstrip("+~")
    return any(fnmatchcase(key, pattern) for pattern in replicate_keys)


def split_replicates(
    overrides: Iterable[str], replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(group, replicate)`` overrides of one job, each sorted: the group names what is
    compared, the replicate says which repetition this job is."""
    replicate_keys = tuple(replicate_keys)
    group, rep = [], []
    for o in normalise_overrides(list(overrides)):
        (rep if is_replicate_key(parse_override(o)[0], replicate_keys) else group).append(o)
    return tuple(group), tuple(rep)
