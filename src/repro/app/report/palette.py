"""The report's colours: one colour per gesture in every figure, and neutral colours for what
is not a gesture (series of an ablation axis, single lines).

A gesture's colour follows the vocabulary's order (``repro.data.schema.DEFAULT_GESTURES``
first, then the run's further classes in their order), so ``wave`` has the same colour in the
feature distributions, the scatter plots, the component ellipses and the silhouette plot of
every report. A GMM component is drawn in the colour of the gesture it is mapped to (the run's
``mapping``); components mapped to the same gesture are told apart by line style / hatch, and
unmapped ones are grey.
"""
from __future__ import annotations

from typing import Iterable, Mapping

from repro.data.schema import DEFAULT_GESTURES

__all__ = ["GESTURE_PALETTE", "SERIES_PALETTE", "UNMAPPED", "gesture_colours", "component_colours"]

GESTURE_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
"""Colours of gestures, in vocabulary order (matplotlib's tab10 without grey and olive)."""

SERIES_PALETTE = ("#333333", "#8c8c8c", "#b15928", "#6a3d9a", "#01665e", "#c51b7d", "#4d4d4d", "#7f3b08")
"""Colours of things that are not gestures (series of an ablation axis): none is a gesture's."""

UNMAPPED = "#aaaaaa"


def gesture_colours(classes: Iterable[str]) -> dict[str, str]:
    """Colour of every gesture in ``classes``: the vocabulary's gestures keep their fixed
    colour whatever the run's classes are; others follow in order."""
    order = list(DEFAULT_GESTURES) + [c for c in classes if c not in DEFAULT_GESTURES]
    return {c: GESTURE_PALETTE[order.index(c) % len(GESTURE_PALETTE)] for c in classes}


def component_colours(components: Iterable[int], mapping: Mapping[str, str], classes: Iterable[str]) -> dict[int, str]:
    """Colour of each GMM component: the colour of the gesture it is mapped to (``UNMAPPED`` if none)."""
    colours = gesture_colours(list(classes))
    return {int(k): colours.get(mapping.get(str(int(k))), UNMAPPED) for k in components}
