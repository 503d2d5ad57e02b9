"""The ontology's names for the rules' vocabulary: activity classes, attribute
properties and value individuals, each derived in one function.

An activity is one name everywhere users read it (the rules' name). OWL
needs one class per scope, though, because the two scopes' definitions
differ (table 2's ``Idle`` is a hand-frame, table 4's a frame): a two-hand
activity whose name is also a one-hand activity's gets the class
``TwoHand<Name>``. :func:`class_name` is the one place that rule lives; the
facts, the generated definitions, the SWRL rules and the cross-check all
call it.

>>> class_name("both", "Idle"), class_name("hand", "Idle"), class_name("hand", "Grasp")
('TwoHandIdle', 'Idle', 'Take')
"""
from __future__ import annotations

import re
from functools import lru_cache

from rdflib import URIRef
from rdflib.namespace import Namespace

from .namespace import BASE, VR
from ..rules import Rules, packaged_rules

__all__ = ["class_name", "class_iri", "core_activity_classes", "attribute_property", "observed",
           "value_name", "value_iri", "scope_class"]

_NS = Namespace(BASE)

#: Core terms an activity class must not be named like (unless it is one of the core's activity classes).
_RESERVED = frozenset(VR._extras) | frozenset(VR.__annotations__)


def _local(name: str) -> str:
    """``name`` as an IRI local name usable in SWRL text: word characters only."""
    s = re.sub(r"\W+", "_", name).strip("_")
    if not s:
        raise ValueError(f"activity name {name!r} gives no usable class name")
    if s[0].isdigit():
        s = "A" + s
    return s


def _scoped(scope: str, name: str, rules: Rules) -> str:
    name = rules.name_of(name)
    local = _local(name)
    if scope == "both" and name in rules.activity_names("hand"):
        local = "TwoHand" + local
    return local


@lru_cache(maxsize=1)
def core_activity_classes() -> frozenset:
    """The activity classes the core ontology declares: those of the packaged rules' activities.

    >>> sorted(core_activity_classes())[:3]
    ['Approach', 'Idle', 'PinInHole']
    """
    rules = packaged_rules()
    return frozenset(_scoped(a.scope, a.name, rules) for a in rules.activities)


def class_name(scope: str, name: str, rules: Rules | None = None) -> str:
    """The local name of the class of activity ``name`` in ``scope``.

    Parameters
    ----------
    scope : {"hand", "both"}
    name : str
        The activity's name (aliases are resolved with ``rules.name_of``).
    rules : Rules, optional
        By default the packaged rules.

    Returns
    -------
    str
        ``name`` itself (non-word characters as ``_``), or ``TwoHand<name>``
        for a two-hand activity whose name is also a one-hand activity.

    Raises
    ------
    ValueError
        The name would clash with a core term that is not an activity.
    """
    rules = packaged_rules() if rules is None else rules
    local = _scoped(scope, name, rules)
    if local in _RESERVED and local not in core_activity_classes():
        raise ValueError(f"activity {rules.name_of(name)!r}: its class name {local!r} is a core "
                         "ontology term; rename the activity")
    return local


def class_iri(scope: str, name: str, rules: Rules | None = None) -> URIRef:
    """The class IRI of activity ``name`` in ``scope`` (see :func:`class_name`)."""
    return _NS[class_name(scope, name, rules)]


def attribute_property(attribute: str) -> str:
    """Local name of the property of ``attribute`` (``ObjectInHand`` -> ``objectInHand``)."""
    return attribute[:1].lower() + attribute[1:]


def value_name(attribute: str, value: str) -> str:
    """Local name of the value individual (``Moving``, ``Move`` -> ``Moving_Move``)."""
    return f"{attribute}_{value}"


def value_iri(attribute: str, value: str) -> URIRef:
    """IRI of the individual for ``value`` of ``attribute``."""
    return _NS[value_name(attribute, value)]


def scope_class(scope: str) -> str:
    """``HandFrame`` for one-hand activities, ``Frame`` for two-hand ones."""
    return {"hand": "HandFrame", "both": "Frame"}[scope]


@lru_cache(maxsize=1)
def _observed() -> dict:
    """Activity class -> what its frames observe, read from the core ontology's alignment axioms."""
    from rdflib import Graph
    from rdflib.namespace import OWL, RDFS
    from .namespace import DUL
    from .ontology_files import CORE_TTL, ontology_dir
    g = Graph().parse(str(ontology_dir() / CORE_TTL), format="turtle")
    out = {}
    for cls, r in g.subject_objects(RDFS.subClassOf):
        if g.value(r, OWL.onProperty) != VR.observes:
            continue
        target = g.value(r, OWL.someValuesFrom)
        if g.value(target, OWL.onProperty) == DUL.executesTask:
            out[cls] = ("action", g.value(target, OWL.someValuesFrom))
        else:
            out[cls] = ("state", target)
    return out


def observed(scope: str, name: str, rules: Rules | None = None) -> tuple[str, URIRef]:
    """What the frames of activity ``name`` observe, as the core ontology aligns it to SOMA.

    Returns
    -------
    ("action", task class) or ("state", state class)
        An action executes an individual of the SOMA task class; a state
        (Idle's rest) is an individual of the state class. An activity the
        core does not align (a user's) is an action of ``SOMA:PhysicalTask``.

    >>> kind, cls = observed("hand", "Reach"); kind, cls.rsplit("#")[1]
    ('action', 'Reaching')
    >>> kind, cls = observed("both", "Idle"); kind, cls.rsplit("#")[1]
    ('state', 'Resting')
    """
    from .namespace import SOMA
    kind = _observed().get(class_iri(scope, name, rules))
    return kind if kind is not None else ("action", SOMA.PhysicalTask)
