"""The distinct labelled frames of a facts file, and whether a reasoner finds them consistent.

A recording's facts type every labelled frame and hand-frame with its
activity class and give it its attribute values. Whether they agree with the
ontology's definitions depends only on the (scope, attribute values,
activity class) of each frame, so a reasoner needs one individual per
distinct triple of these, not one per frame (HermiT on every
frame of a recording takes minutes; on the distinct ones, a second).

>>> sig = FrameSignature("hand", (("Moving", "Move"),), "Reach")
>>> sig.values()
{'Moving': 'Move'}
"""
from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass
from typing import Iterable

from rdflib import RDF

from .namespace import BASE, VR
from .naming import attribute_property, value_iri
from ..rules import FEATURES, Rules, load_rules

__all__ = ["FrameSignature", "frame_signatures", "consistent"]


@dataclass(frozen=True, order=True)
class FrameSignature:
    """What a reasoner needs of one labelled frame: its scope, attribute values and class."""
    scope: str                                # "hand" (a hand-frame) or "both" (a frame)
    combo: tuple[tuple[str, str], ...]        # (attribute, value) in FEATURES order; empty: none written
    activity: str | None                      # the activity class's local name, None: unlabelled

    def values(self) -> dict[str, str]:
        """The attribute values as a dict."""
        return dict(self.combo)


def _value_table(rules: Rules) -> dict[str, dict[str, tuple[str, str]]]:
    out: dict[str, dict[str, tuple[str, str]]] = {}
    for scope in FEATURES:
        for att in rules.features(scope):
            prop = f"<{BASE}{attribute_property(att.name)}>"
            for v in att.values:
                out.setdefault(prop, {})[f"<{value_iri(att.name, v)}>"] = (att.name, v)
    return out


def frame_signatures(path: str | os.PathLike, rules: Rules | None = None) -> Counter:
    """Count the frames of an N-Triples facts file (:func:`~.facts.write_facts`) by signature.

    Returns
    -------
    collections.Counter
        :class:`FrameSignature` -> number of frames (``scope == "both"``) or
        hand-frames (``"hand"``) with it.
    """
    rules = rules if rules is not None else load_rules()
    table = _value_table(rules)
    rdf_type = f"<{RDF.type}>"
    scope_of = {f"<{VR.HandFrame}>": "hand", f"<{VR.Frame}>": "both"}
    subjects: dict[str, list] = {}            # subject -> [scope, {attribute: value}, class]
    with open(path, encoding="utf-8") as f:
        for line in f:
            s, p, o = line.rstrip(" .\n").split(" ", 2)
            if p == rdf_type:
                rec = subjects.get(s)
                if o in scope_of:
                    if rec is None:
                        rec = subjects[s] = [None, {}, None]
                    rec[0] = scope_of[o]
                elif o.startswith("<" + BASE):
                    if rec is None:
                        rec = subjects[s] = [None, {}, None]
                    rec[2] = o[1 + len(BASE):-1]
            else:
                vals = table.get(p)
                if vals is not None:
                    rec = subjects.get(s)
                    if rec is None:
                        rec = subjects[s] = [None, {}, None]
                    att, v = vals[o]
                    rec[1][att] = v
    out: Counter = Counter()
    for scope, combo, cls in subjects.values():
        if scope is None:                     # a segment's or another individual's type
            continue
        ordered = tuple((a, combo[a]) for a in FEATURES[scope] if a in combo)
        out[FrameSignature(scope, ordered, cls)] += 1
    return out


def consistent(signatures: Iterable[FrameSignature], activities: str | os.PathLike | bytes | None = None) -> bool:
    """Whether HermiT finds the core ontology, the definitions and these frames consistent.

    Parameters
    ----------
    signatures : iterable of FrameSignature
        One individual each, typed with its scope's class and its activity
        class, with its attribute values.
    activities : path or bytes, optional
        The activity definitions (default: the packaged ``activities.owl``).

    Raises
    ------
    ReasonerUnavailable
        No Java runtime.
    ReasonerError
        HermiT failed for another reason than inconsistency.
    """
    from . import owl
    sigs = list(signatures)
    world = owl.new_world()
    owl.load_core(world)
    owl.load_activities(world, activities)
    for scope in FEATURES:
        mine = [s for s in sigs if s.scope == scope]
        owl.add_individuals(world, scope, [s.values() for s in mine],
                            classes=[s.activity for s in mine])
    try:
        owl.run_hermit(world, len(sigs))
    except owl.InconsistentOntology:
        return False
    return True
