"""Holm's adjustment over the family of measured claims, shown beside each raw verdict.

The family is every test a *measured* claim's verdict rests on (the predictive check of a point
value or a count; the difference and the equivalence test of a comparison), in the replicates
judged together. Claims that are not evidence, claims below ``min_replicates`` and rules that
rest on an interval rather than a test (``within``, ``dominant_axes``, ...) are not members. Each
member's p-value is adjusted by :func:`repro.evaluation.hypothesis_tests.holm`, and the claim's verdict is decided
again from the adjusted values by the rule's own ``decide``: ``verdict_holm`` is the same rule
at a family-wise 5 % level, never a second rule.
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

from repro.claims.estimands import deciding_test
from repro.evaluation.hypothesis_tests import holm

__all__ = ["adjust_family"]


def adjust_family(records: Sequence[dict[str, Any]], outcomes: Sequence[Mapping[str, Any]],
                  members: Sequence[bool]) -> None:
    """Add ``tests`` ({name: {p, p_holm}}), ``p_value``, ``p_holm``, ``verdict_holm`` and
    ``holm_family`` (the number of tests adjusted together; ``None`` outside the family) to every
    record, in place.

    ``members[i]`` says whether claim ``i`` belongs to the family; a claim outside it keeps its
    verdict as ``verdict_holm`` and has ``p_holm`` ``None``.
    """
    keys = [(i, name) for i, (o, member) in enumerate(zip(outcomes, members)) if member
            for name, p in (o.get("tests") or {}).items() if p is not None]
    adjusted = holm([outcomes[i]["tests"][name] for i, name in keys])
    by_claim: dict[int, dict[str, float]] = {}
    for (i, name), p in zip(keys, adjusted):
        by_claim.setdefault(i, {})[name] = p
    for i, (rec, o) in enumerate(zip(records, outcomes)):
        raw = dict(o.get("tests") or {})
        adj = by_claim.get(i)
        rec["tests"] = {name: {"p": p, "p_holm": None if adj is None else adj.get(name)} for name, p in raw.items()}
        which = deciding_test(rec["rule"], rec["verdict"]) if raw else None
        rec["p_value"] = raw.get(which) if which else None
        if adj is None:
            rec["p_holm"], rec["verdict_holm"], rec["holm_family"] = None, rec["verdict"], None
            continue
        rec["verdict_holm"] = o["decide"]({name: adj.get(name) for name in raw})
        which_holm = deciding_test(rec["rule"], rec["verdict_holm"])
        rec["p_holm"] = adj.get(which_holm) if which_holm else None
        rec["holm_family"] = len(keys)
