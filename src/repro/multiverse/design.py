"""The knobs of a multiverse and its worlds: a seeded ``scipy.stats.qmc`` design over their ranges."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy.stats import qmc

from repro.config.multiverse import DesignMethod, MultiverseConfig
from repro.errors import ConfigError

__all__ = ["Knob", "knobs_of", "design"]


@dataclass(frozen=True)
class Knob:
    """One axis: its name, range and whether it takes integer values (inclusive ends)."""

    name: str
    target: str
    low: float
    high: float
    integer: bool = False
    scale: bool = False


def knobs_of(cfg: MultiverseConfig, realism_ranges: Mapping[str, tuple[float, float]] | None = None) -> list[Knob]:
    """The knobs of a multiverse config, ranges resolved and checked (one line naming the field).

    ``realism_ranges``: where ``range_from: realism`` looks (default
    :data:`repro.realism.calibration.KNOB_RANGES`).
    """
    if realism_ranges is None:
        from repro.realism.calibration import KNOB_RANGES as realism_ranges  # the one place those bounds live
    if not cfg.knobs:
        raise ConfigError(f"multiverse '{cfg.name}': knobs is empty; expected at least one knob with a range")
    out, seen = [], set()
    for i, k in enumerate(cfg.knobs):
        where = f"multiverse '{cfg.name}' knobs[{i}]"
        if not k.name or not k.target:
            raise ConfigError(f"{where}: expected a name and a target (a path under data.synth, or 'variability')")
        if k.name in seen:
            raise ConfigError(f"{where}: knob name '{k.name}' is used twice")
        seen.add(k.name)
        low, high = k.low, k.high
        if k.range_from is not None:
            if k.range_from != "realism":
                raise ConfigError(f"{where} ({k.name}).range_from: expected 'realism', got '{k.range_from}'")
            key = k.target.rsplit(".", 1)[-1]
            if key not in realism_ranges:
                raise ConfigError(f"{where} ({k.name}): range_from realism, but '{key}' is not one of "
                                  f"{sorted(realism_ranges)}")
            if low is not None or high is not None:
                raise ConfigError(f"{where} ({k.name}): give either range_from or low/high, not both")
            low, high = realism_ranges[key]
        if low is None or high is None:
            raise ConfigError(f"{where} ({k.name}): expected low and high (or range_from: realism)")
        low, high = float(low), float(high)
        if not (math.isfinite(low) and math.isfinite(high)) or low > high:
            raise ConfigError(f"{where} ({k.name}): expected finite low <= high, got [{low}, {high}]")
        if k.integer and (low != int(low) or high != int(high)):
            raise ConfigError(f"{where} ({k.name}): an integer knob needs integer low/high, got [{low}, {high}]")
        out.append(Knob(k.name, k.target, low, high, bool(k.integer), bool(k.scale)))
    return out


def _round(x: float) -> float:
    """Six significant digits: the value a world is run with is the value it is recorded with."""
    return float(f"{x:.6g}")


def design(knobs: Sequence[Knob], n: int, *, method: DesignMethod | str = DesignMethod.sobol,
           seed: int = 0) -> list[dict[str, float]]:
    """``n`` worlds: knob name -> value, from a scrambled, seeded ``scipy.stats.qmc`` design.

    Sobol points are the first ``n`` of the scrambled sequence (balanced when ``n`` is a power
    of two); an integer knob's unit interval is cut into ``high - low + 1`` equal cells.
    Same knobs, ``n``, method and seed give the same worlds on any machine (values rounded to
    six significant digits).
    """
    method = DesignMethod(getattr(method, "value", method))
    d = len(knobs)
    if n < 1 or d < 1:
        raise ConfigError(f"a design needs n >= 1 worlds and >= 1 knob, got n={n}, {d} knobs")
    if method is DesignMethod.sobol:
        sampler = qmc.Sobol(d, scramble=True, seed=np.random.default_rng(seed))
        m = int(math.ceil(math.log2(n)))
        u = sampler.random_base2(m)[:n]
    else:
        u = qmc.LatinHypercube(d, seed=np.random.default_rng(seed)).random(n)
    worlds = []
    for row in u:
        w = {}
        for k, x in zip(knobs, row):
            if k.integer:
                cells = int(k.high - k.low) + 1
                w[k.name] = float(min(int(k.low) + int(math.floor(x * cells)), int(k.high)))
            else:
                w[k.name] = _round(k.low + float(x) * (k.high - k.low))
        worlds.append(w)
    return worlds
