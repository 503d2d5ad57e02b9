"""What the rules define: attributes, activities, the robot's primitives and plans, and the
:class:`Rules` that hold them and answer questions of them.

:mod:`.rules` reads and validates them from YAML (``load_rules``), and is
where the rest of the project takes these names from.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field, fields
from collections import namedtuple

from .errors import VrdemoError

__all__ = ["RulesError", "Thresholds", "HandThresholds", "AttributeDef", "ActivityDef", "PrimitiveDef",
           "PlanDef", "Rules", "SCOPES", "ROLES", "FEATURES", "REQUIRED_THRESHOLDS", "EFFECT_TESTS",
           "NotNewDef", "EffectDef", "OnTopOfDef", "UnknownDef"]

SCOPES = ("hand", "both")
#: What an activity does for a plan (see :attr:`ActivityDef.role`).
ROLES = ("action", "idle", "join")
#: Attributes the tree sees, per scope, in this order (paper tables 2 and 4).
FEATURES = {
    "hand": ("Moving", "ObjectInHand", "ObjectActedOn", "HandState"),
    "both": ("Moving", "ObjectDistance", "CollideFlag", "ConnectFlag"),
}


class RulesError(VrdemoError, ValueError):
    """A rules file breaks the rules schema; the message names file and entry."""


@dataclass(frozen=True)
class Thresholds:
    """The rules' thresholds (``rules/attributes.yaml``, where each says why it has its value).

    SI units: metres, seconds, radians, and cosine distances. Every stage
    takes them by name from this one object.

    >>> from vrdemo.reasoner.rules import load_rules
    >>> load_rules().thresholds.alpha
    0.1
    """
    # Moving (table 1): the hand's smoothed speed against on/off thresholds
    speed_window: float
    speed_on: float
    speed_off: float
    angular_on: float
    angular_off: float
    # ObjectActedOn (table 1)
    acted_on_radius: float
    approach_speed: float
    approach_heading: float
    acted_on_hold: float
    recede_speed: float
    # ObjectInHand derived from grips
    grasp_radius: float
    # ObjectDistance (table 3)
    alpha: float
    facing_cos: float
    # Connect-flag (equations 1 and 2) and its hysteresis
    epsilon_d: float
    epsilon_cos: float
    epsilon_d_keep: float
    epsilon_cos_keep: float
    # Collide-flag and its hysteresis
    contact_margin: float
    contact_keep: float
    # the stage after the trees (reasoner/onsets.py)
    onset_window: float
    onset_floor: float
    onset_max_back: float
    settle_floor: float

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every threshold's name, in the order of the fields."""
        return tuple(f.name for f in fields(cls))

    def as_dict(self) -> dict[str, float]:
        """The thresholds as a plain mapping (name -> value), for printing and files."""
        return {n: getattr(self, n) for n in self.names()}

    def hand(self) -> "HandThresholds":
        """The thresholds of the per-hand kernels, as they take them (:class:`HandThresholds`)."""
        return HandThresholds(*(getattr(self, n) for n in HandThresholds._fields))


#: The thresholds the per-hand kernels read, by name (a named tuple, which compiled code takes).
HandThresholds = namedtuple("HandThresholds", (
    "speed_on", "speed_off", "angular_on", "angular_off", "acted_on_radius", "approach_speed",
    "approach_heading", "acted_on_hold", "recede_speed", "grasp_radius"))


#: Every threshold a rules folder must give (the packaged ``attributes.yaml`` gives them all).
REQUIRED_THRESHOLDS = Thresholds.names()




@dataclass(frozen=True)
class AttributeDef:
    """An attribute of the rules: its name, scopes (hand, both), values, how it is computed, its file."""
    name: str
    scope: tuple[str, ...]
    values: tuple[str, ...]
    computed: str = ""
    source: str = ""


@dataclass(frozen=True)
class ActivityDef:
    """An activity: the attribute values that define it, in one scope.

    ``when`` is a tuple of ``(attribute, value)`` pairs in feature order; an
    attribute not named matches any value.
    """
    name: str
    scope: str
    when: tuple[tuple[str, str], ...]
    aliases: tuple[str, ...] = ()
    description: str = ""
    source: str = ""
    #: ``action`` (the default: a step of a plan), ``idle`` (nothing is done:
    #: no step), or ``join`` (two sub-assemblies are joined: one step per snap).
    role: str = "action"
    #: Colour of the activity in pictures (``#rrggbb``), or "" for one picked in order.
    colour: str = ""
    #: Seconds: a run of this activity shorter than this is a fragment, and
    #: joins its neighbours in a plan (0: every run counts).
    min_duration: float = 0.0
    #: m/s: a hand movement of this activity comes to rest below this speed
    #: (:mod:`~.onsets`); None: the rules' ``settle_floor`` threshold.
    settle_floor: float | None = None
    #: The effects the activity produces on the parts it lets go of (names of the rules'
    #: ``unknown.effects``, ``rules/unknown.yaml``): a release whose effect none of the
    #: activities around it produce is unknown (:mod:`~.unknown`).
    produces: tuple[str, ...] = ()

    @property
    def pattern(self) -> dict[str, str]:
        return dict(self.when)

    def matches(self, values: dict[str, str]) -> bool:
        return all(values.get(a) == v for a, v in self.when)


#: How an effect of ``unknown.effects`` is established after a release (:mod:`~.unknown`):
#: ``snap`` (the part is joined: a snap, given or derived, names it at the release),
#: ``relation`` (a derived relation of ``unknown.relations`` holds between the part and
#: another), ``otherwise`` (none of the effects before it holds).
EFFECT_TESTS = ("snap", "relation", "otherwise")


@dataclass(frozen=True)
class NotNewDef:
    """A combination of attribute values no activity defines, left undefined on purpose: its runs
    are no activity, not a new one (``unknown.patterns.not_new``)."""
    scope: str
    when: tuple[tuple[str, str], ...]
    why: str = ""
    source: str = ""

    def matches(self, values: dict[str, str]) -> bool:
        return all(values.get(a) == v for a, v in self.when)


@dataclass(frozen=True)
class EffectDef:
    """An effect a release can have on the part let go (``unknown.effects``), in precedence order."""
    name: str
    test: str                  # one of EFFECT_TESTS
    relation: str = ""         # for test "relation": the relation's name
    description: str = ""


@dataclass(frozen=True)
class OnTopOfDef:
    """``on_top_of(a, b)``: a rests on b's top face (``unknown.relations.on_top_of``).

    ``gap`` is a's lowest point minus b's highest point, in metres: it must lie
    within ``[gap_min, gap_max]``; a's centre, seen from b's frame, lies over
    b's upward face, at least ``inset`` m inside its edges; that face's normal
    is within ``max_tilt`` radians of straight up.

    Its *approach* (the act of setting a on b, before a is let go) holds where
    a is over b's upward face, its centre at least ``approach_inset`` m inside
    the face's edges, and a's lowest point lies from ``gap_min`` up to
    ``approach_height`` times a's own height above b's highest point.
    """
    gap_min: float
    gap_max: float
    inset: float
    max_tilt: float
    approach_height: float
    approach_inset: float


@dataclass(frozen=True)
class UnknownDef:
    """What makes a segment unknown (``rules/unknown.yaml``, ``unknown:``)."""
    #: s: a run of frames no definition covers, shorter than this, is a fragment (not reported)
    min_duration: float
    not_new: tuple[NotNewDef, ...]
    effects: tuple[EffectDef, ...]
    #: s after a release at which the part's pose is read (it has come to rest)
    settle: float
    #: s either side of the release within which a snap naming the part joins it
    snap_window: float
    on_top_of: OnTopOfDef
    sources: tuple[str, ...] = ()

    def effect(self, name: str) -> EffectDef:
        for e in self.effects:
            if e.name == name:
                return e
        raise KeyError(name)


@dataclass(frozen=True)
class PrimitiveDef:
    """A robot primitive of the plan library: what it does, what is checked after it, its time limit."""
    name: str
    postcondition: str
    time_limit: float
    does: str = ""
    source: str = ""


@dataclass(frozen=True)
class PlanDef:
    """How the robot performs an activity: primitives in order, each with the postcondition checked.

    ``steps`` is a tuple of ``(primitive, postcondition)``; the postcondition is
    the primitive's own unless the plan names another for it.
    """
    activity: str
    steps: tuple[tuple[str, str], ...]
    source: str = ""


@dataclass(frozen=True)
class Rules:
    thresholds: Thresholds
    attributes: tuple[AttributeDef, ...]
    activities: tuple[ActivityDef, ...]
    sources: tuple[str, ...] = ()
    extra: dict = field(default_factory=dict, compare=False)
    #: Activity names in the order reports and pictures show them (the rules'
    #: ``report_order``, then every other activity in the order defined).
    report_order: tuple[str, ...] = ()
    #: The plan library (``rules/plans.yaml``): primitives by name, plans by activity name.
    primitives: dict = field(default_factory=dict, compare=False)
    plans: dict = field(default_factory=dict, compare=False)
    #: What makes a segment unknown (``rules/unknown.yaml``); None when no rules file says.
    unknown: UnknownDef | None = field(default=None, compare=False)

    def plan_for(self, activity: str) -> PlanDef:
        """The plan of ``activity`` (or an alias); a :class:`RulesError` says when there is none.

        >>> from vrdemo.reasoner.rules import load_rules
        >>> [p for p, _ in load_rules().plan_for("Grasp").steps]
        ['find', 'approach', 'grasp', 'lift']
        """
        try:
            name = self.canonical(activity)
        except KeyError:
            name = activity
        if name not in self.plans:
            raise RulesError(f"rules: activity {activity!r} has no plan in the plan library "
                             f"(add one under 'plans:' in a rules file; see rules/plans.yaml)")
        return self.plans[name]

    def activity(self, name: str, scope: str | None = None) -> ActivityDef:
        """The definition of activity ``name`` (or an alias), in ``scope`` if given (else the first)."""
        name = self.canonical(name)
        for a in self.activities:
            if a.name == name and (scope is None or a.scope == scope):
                return a
        raise KeyError(name)

    def with_role(self, role: str) -> frozenset[str]:
        """Names of the activities whose role is ``role`` (``action``, ``idle`` or ``join``).

        >>> from vrdemo.reasoner.rules import load_rules
        >>> sorted(load_rules().with_role("join"))
        ['PinInHole']
        """
        return frozenset(a.name for a in self.activities if a.role == role)

    def colour(self, name: str) -> str:
        """The colour the rules give activity ``name`` ("" when they give none)."""
        for a in self.activities:
            if a.name == name and a.colour:
                return a.colour
        return ""

    def attribute(self, name: str) -> AttributeDef:
        for a in self.attributes:
            if a.name == name:
                return a
        raise KeyError(name)

    def features(self, scope: str) -> tuple[AttributeDef, ...]:
        return tuple(self.attribute(n) for n in FEATURES[scope])

    def activities_for(self, scope: str) -> tuple[ActivityDef, ...]:
        return tuple(a for a in self.activities if a.scope == scope)

    def activity_names(self, scope: str | None = None) -> tuple[str, ...]:
        seen: dict[str, None] = {}
        for a in self.activities:
            if scope is None or a.scope == scope:
                seen.setdefault(a.name, None)
        return tuple(seen)

    def canonical(self, name: str) -> str:
        """The activity name for ``name`` or one of its aliases."""
        for a in self.activities:
            if name == a.name or name in a.aliases:
                return a.name
        raise KeyError(name)

    def name_of(self, label):
        """The activity name for ``label`` or one of its aliases; any other label (or ``None``) as it is.

        >>> from vrdemo.reasoner.rules import load_rules
        >>> r = load_rules()
        >>> r.name_of("Grasp"), r.name_of("Juggling"), r.name_of(None)
        ('Take', 'Juggling', None)
        """
        try:
            return self.canonical(label)
        except KeyError:
            return label

    def aliases(self) -> dict[str, str]:
        return {al: a.name for a in self.activities for al in a.aliases}

    def space(self, scope: str) -> list[dict[str, str]]:
        """Every combination of the scope's attribute values (the finite attribute space)."""
        feats = self.features(scope)
        return [dict(zip((f.name for f in feats), combo))
                for combo in itertools.product(*(f.values for f in feats))]

    def samples(self, scope: str) -> list[tuple[dict[str, str], str]]:
        """Training samples (s, c(s)) of the paper's equation 3, one per point of each pattern."""
        out = []
        for combo in self.space(scope):
            for act in self.activities_for(scope):
                if act.matches(combo):
                    out.append((combo, act.name))
        return out
