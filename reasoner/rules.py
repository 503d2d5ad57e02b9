"""Activity rules: attributes, thresholds and activities, read from YAML.

What they define (:class:`Rules` and its parts) is in :mod:`.rule_defs`;
this module reads, validates and merges the files, and gives those names on.

The packaged folder ``rules/`` holds the paper's attributes (tables 1 and 3)
and activities (tables 2 and 4). Users add activities, or override
thresholds, by putting YAML files of their own in a folder and passing it
(``vrdemo --rules DIR``); no code changes. Files are read with
``yaml.safe_load`` only and validated on load: every problem is one
:class:`RulesError` naming the file and the entry.

>>> rules = load_rules()
>>> [a.name for a in rules.activities_for("hand")][:3]
['Idle', 'Reach', 'Take']
>>> rules.canonical("Grasp")
'Take'
"""
from __future__ import annotations

import itertools
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Iterable

import yaml

from .rule_defs import (EFFECT_TESTS, FEATURES, REQUIRED_THRESHOLDS, ROLES, SCOPES, ActivityDef, AttributeDef,
                        EffectDef, NotNewDef, OnTopOfDef, PlanDef, PrimitiveDef, Rules, RulesError, Thresholds,
                        UnknownDef)

__all__ = ["RulesError", "Thresholds", "AttributeDef", "ActivityDef", "PrimitiveDef", "PlanDef", "Rules", "load_rules",
           "parse_rules", "packaged_rules", "SCOPES", "ROLES", "FEATURES", "REQUIRED_THRESHOLDS", "packaged_rules_dir"]



def _only_keys(d: dict, keys, where: str) -> None:
    """A rules entry has no key but ``keys``: else one line naming the entry and the key."""
    for key in d:
        if key not in keys:
            raise RulesError(f"{where}: unknown key {key!r}")


@lru_cache(maxsize=1)
def packaged_rules() -> Rules:
    """The packaged rules, read once: the vocabulary of every function given no :class:`Rules`."""
    return load_rules()


def packaged_rules_dir() -> Path:
    return Path(str(resources.files("vrdemo.rules")))


def load_rules(extra_dirs: Iterable[str | Path] = (), *, packaged: bool = True) -> Rules:
    """Read the packaged rules, then every ``*.yaml`` of each folder in ``extra_dirs``."""
    docs = []
    dirs = ([packaged_rules_dir()] if packaged else []) + [Path(d) for d in extra_dirs]
    for d in dirs:
        if not d.is_dir():
            raise RulesError(f"{d}: not a folder of rules")
        for path in sorted(d.glob("*.yaml")) + sorted(d.glob("*.yml")):
            docs.append((str(path), _read_yaml(path)))
    return parse_rules(docs)


def _read_yaml(path: Path):
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f": line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise RulesError(f"{path}{where}: not valid YAML ({problem})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise RulesError(f"{path}: cannot read ({e})") from None


def _value_str(v) -> str:
    if isinstance(v, bool):
        return "True" if v else "False"
    if v is None:
        return "Null"
    return str(v)


_SECTIONS = {"version", "thresholds", "attributes", "activities", "plans", "primitives", "learnt", "report_order",
             "unknown"}
_ACTIVITY_KEYS = ("name", "scope", "when", "aliases", "description", "role", "colour", "min_duration",
                  "settle_floor", "produces")


def parse_rules(docs: list[tuple[str, object]]) -> Rules:
    """Validate and merge rules documents ``(source name, parsed YAML)``.

    Later documents may override thresholds and add attributes and activities.
    """
    thresholds: dict[str, float] = {}
    attributes: dict[str, AttributeDef] = {}
    raw_acts: list[tuple[str, int, dict]] = []
    report_order: list[tuple[str, str]] = []
    primitives: dict[str, PrimitiveDef] = {}
    raw_plans: list[tuple[str, int, object]] = []
    extra: dict = {}
    raw_unknown: list[tuple[str, object]] = []
    for src, doc in docs:
        if doc is None:
            continue
        _check_document(src, doc)
        _parse_thresholds(src, doc.get("thresholds"), thresholds)
        _parse_attributes(src, doc.get("attributes"), attributes)
        raw_acts += [(src, i, act) for i, act in enumerate(doc.get("activities") or [])]
        report_order += _report_names(src, doc.get("report_order"))
        _parse_primitives(src, doc.get("primitives"), primitives)
        if doc.get("plans") is not None:
            if not isinstance(doc["plans"], list):
                raise RulesError(f"{src}: plans: must be a list")
            raw_plans.extend((src, i, plan) for i, plan in enumerate(doc["plans"]))
        if doc.get("learnt") is not None:
            extra.setdefault("learnt", []).append((src, doc["learnt"]))
        if doc.get("unknown") is not None:
            raw_unknown.append((src, doc["unknown"]))
    _check_thresholds(thresholds, docs[0][0] if docs else "rules")
    _check_features(attributes)
    names = _Names()
    activities = [names.add(_parse_activity(src, i, act, attributes)) for src, i, act in raw_acts]
    _check_overlaps(activities, attributes)
    order = _order(report_order, names.all, activities)
    plans = _parse_plans(raw_plans, primitives, names.all)
    unknown = _parse_unknown(raw_unknown, attributes)
    _check_produces(activities, unknown)
    return Rules(Thresholds(**thresholds), tuple(attributes.values()), tuple(activities),
                 tuple(s for s, _ in docs), extra, order, primitives, plans, unknown)


def _check_document(src: str, doc) -> None:
    """A rules file is a mapping of known sections, of version 1, each of the right kind."""
    if not isinstance(doc, dict):
        raise RulesError(f"{src}: a rules file must be a mapping with keys like "
                         "'thresholds', 'attributes', 'activities'")
    for key in doc:
        if key not in _SECTIONS:
            raise RulesError(f"{src}: unknown section {key!r} (expected one of {', '.join(sorted(_SECTIONS))})")
    if doc.get("version", 1) != 1:
        raise RulesError(f"{src}: version {doc.get('version')!r} is not supported (expected 1)")
    for section, kind in (("thresholds", dict), ("attributes", list), ("activities", list)):
        if doc.get(section) is not None and not isinstance(doc[section], kind):
            raise RulesError(f"{src}: {section}: must be a {'mapping' if kind is dict else 'list'}")


def _parse_thresholds(src: str, section, out: dict) -> None:
    """A file's thresholds into ``out`` (a later file overrides an earlier one's)."""
    for k, v in (section or {}).items():
        if k not in REQUIRED_THRESHOLDS:
            raise RulesError(f"{src}: thresholds.{k}: unknown threshold (known: {', '.join(REQUIRED_THRESHOLDS)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v < 0:
            raise RulesError(f"{src}: thresholds.{k}: must be a non-negative number, got {v!r}")
        out[str(k)] = float(v)


def _check_thresholds(thresholds: dict, src: str) -> None:
    """Every threshold is given, and the pairs that must be ordered are."""
    missing = [t for t in REQUIRED_THRESHOLDS if t not in thresholds]
    if missing:
        raise RulesError(f"{src}: thresholds: missing {', '.join(missing)}")
    if thresholds["onset_window"] > thresholds["speed_window"]:
        raise RulesError(f"rules: thresholds.onset_window ({thresholds['onset_window']:g} s) must not be longer "
                         f"than speed_window ({thresholds['speed_window']:g} s): a movement's edges are placed "
                         f"within the frames the speeds are measured over")
    for on, off in (("speed_on", "speed_off"), ("angular_on", "angular_off")):
        if thresholds[on] < thresholds[off]:
            raise RulesError(f"rules: thresholds.{on} ({thresholds[on]:g}) must not be below "
                             f"{off} ({thresholds[off]:g}): Moving switches on above one, off below the other")


def _parse_attributes(src: str, section, out: dict) -> None:
    """A file's attributes into ``out`` by name."""
    for i, a in enumerate(section or []):
        where = f"{src}: attributes[{i}]"
        if not isinstance(a, dict) or not isinstance(a.get("name"), str):
            raise RulesError(f"{where}: an attribute needs a name")
        where = f"{src}: attribute {a['name']!r}"
        values = a.get("values")
        if not isinstance(values, list) or len(values) < 2:
            raise RulesError(f"{where}: values must be a list of at least two")
        scope = a.get("scope", ["hand"])
        scope = [scope] if isinstance(scope, str) else scope
        for s in scope:
            if s not in SCOPES:
                raise RulesError(f"{where}: unknown scope {s!r} (expected hand or both)")
        vals = tuple(_value_str(v) for v in values)
        if len(set(vals)) != len(vals):
            raise RulesError(f"{where}: repeated value")
        out[a["name"]] = AttributeDef(a["name"], tuple(scope), vals, str(a.get("computed", "")).strip(), src)


def _check_features(attributes: dict) -> None:
    """The attributes the trees see (:data:`FEATURES`) are defined, each in its scope."""
    for scope, names in FEATURES.items():
        for n in names:
            if n not in attributes:
                raise RulesError(f"rules: attribute {n!r} is not defined (needed for {scope} activities)")
            if scope not in attributes[n].scope:
                raise RulesError(f"{attributes[n].source}: attribute {n!r}: scope must include {scope!r}")


def _report_names(src: str, order) -> list[tuple[str, str]]:
    """A file's ``report_order``: ``(file, activity name)`` pairs."""
    if order is None:
        return []
    if not isinstance(order, list) or not all(isinstance(n, str) and n for n in order):
        raise RulesError(f"{src}: report_order: must be a list of activity names")
    return [(src, n) for n in order]


def _number(where: str, key: str, value, what: str) -> float:
    """A non-negative finite number of the activity entry, or a one-line refusal."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < float("inf"):
        raise RulesError(f"{where}: {key} must be a non-negative {what}, got {value!r}")
    return float(value)


def _parse_activity(src: str, i: int, act, attributes: dict) -> ActivityDef:
    """One activity entry, checked against the attributes (names and patterns are checked by :class:`_Names`)."""
    where = f"{src}: activities[{i}]"
    if not isinstance(act, dict) or not isinstance(act.get("name"), str) or not act["name"]:
        raise RulesError(f"{where}: an activity needs a name")
    name = act["name"]
    where = f"{src}: activity {name!r}"
    _only_keys(act, _ACTIVITY_KEYS, where)
    role = act.get("role", "action")
    if role not in ROLES:
        raise RulesError(f"{where}: role must be one of {', '.join(ROLES)}, got {role!r}")
    colour = act.get("colour", "")
    if not isinstance(colour, str) or (colour and not re.fullmatch(r"#[0-9a-fA-F]{6}", colour)):
        raise RulesError(f"{where}: colour must be written #rrggbb, got {colour!r}")
    min_duration = _number(where, "min_duration", act.get("min_duration", 0.0), "number of seconds")
    settle = act.get("settle_floor")
    if settle is not None:
        settle = _number(where, "settle_floor", settle, "speed in m/s")
    scope = act.get("scope", "hand")
    if scope not in SCOPES:
        raise RulesError(f"{where}: unknown scope {scope!r} (expected hand or both)")
    if settle is not None and scope != "hand":
        raise RulesError(f"{where}: settle_floor is for hand movements (scope hand)")
    aliases = act.get("aliases") or []
    if isinstance(aliases, str):
        aliases = [aliases]
    if not isinstance(aliases, list):
        raise RulesError(f"{where}: aliases must be a list of names")
    if not all(isinstance(al, str) and al for al in aliases):
        raise RulesError(f"{where}: aliases must be names")
    produces = act.get("produces") or []
    if isinstance(produces, str):
        produces = [produces]
    if not isinstance(produces, list) or not all(isinstance(e, str) and e for e in produces):
        raise RulesError(f"{where}: produces must be a list of effect names")
    return ActivityDef(name, scope, _pattern(where, scope, act.get("when"), attributes), tuple(aliases),
                       str(act.get("description", "")).strip(), src, role, colour, min_duration, settle,
                       tuple(dict.fromkeys(produces)))


def _pattern(where: str, scope: str, when, attributes: dict) -> tuple[tuple[str, str], ...]:
    """An activity's ``when``: ``(attribute, value)`` pairs in feature order, each value the attribute's."""
    if not isinstance(when, dict) or not when:
        raise RulesError(f"{where}: 'when' must map attributes to values")
    pairs = []
    for attr, val in when.items():
        if attr not in FEATURES[scope]:
            if attr in attributes:
                raise RulesError(f"{where}: attribute {attr!r} is not one of the {scope} "
                                 f"attributes ({', '.join(FEATURES[scope])})")
            raise RulesError(f"{where}: unknown attribute {attr!r}")
        v = _value_str(val)
        if v not in attributes[attr].values:
            raise RulesError(f"{where}: {attr} has no value {v!r} "
                             f"(expected one of {', '.join(attributes[attr].values)})")
        pairs.append((attr, v))
    pairs.sort(key=lambda p: FEATURES[scope].index(p[0]))
    return tuple(pairs)


class _Names:
    """Each activity once per scope, each pattern once, and every name and alias naming one activity."""

    def __init__(self):
        self.scoped: dict[tuple[str, str], str] = {}      # (scope, name) -> file
        self.patterns: dict[tuple[str, tuple], str] = {}  # (scope, pattern) -> name
        self.all: dict[str, str] = {}                     # name or alias -> name

    def add(self, act: ActivityDef) -> ActivityDef:
        where = f"{act.source}: activity {act.name!r}"
        key = (act.scope, act.name)
        if key in self.scoped:
            raise RulesError(f"{where}: defined twice in scope {act.scope!r} (also in {self.scoped[key]})")
        self.scoped[key] = act.source
        pkey = (act.scope, act.when)
        if pkey in self.patterns:
            raise RulesError(f"{where}: same pattern as activity {self.patterns[pkey]!r}")
        self.patterns[pkey] = act.name
        for al in act.aliases:
            owner = self.all.get(al)
            if owner is not None and owner != act.name:
                raise RulesError(f"{where}: alias {al!r} is already the name of {owner!r}")
            self.all[al] = act.name
        if self.all.get(act.name, act.name) != act.name:
            raise RulesError(f"{where}: name is already an alias of {self.all[act.name]!r}")
        self.all[act.name] = act.name
        return act


def _check_overlaps(activities: list[ActivityDef], attributes: dict) -> None:
    """Overlapping patterns (one a specialisation of another) would make the rule samples contradict
    each other: refuse them."""
    for scope in SCOPES:
        acts = [a for a in activities if a.scope == scope]
        feats = [attributes[n] for n in FEATURES[scope]]
        for combo in itertools.product(*(f.values for f in feats)):
            point = dict(zip(FEATURES[scope], combo))
            hits = [a for a in acts if a.matches(point)]
            if len(hits) > 1:
                raise RulesError(f"{hits[1].source}: activity {hits[1].name!r}: pattern overlaps "
                                 f"{hits[0].name!r} at {_fmt(point)}")


def _order(report_order, names: dict, activities) -> tuple[str, ...]:
    """The order of reports: the rules' ``report_order``, then every other activity as defined."""
    order: dict[str, None] = {}
    for src, n in report_order:
        if n not in names:
            raise RulesError(f"{src}: report_order: {n!r} is not an activity")
        order.setdefault(names[n], None)
    for a in activities:
        order.setdefault(a.name, None)
    return tuple(order)


def _parse_primitives(src: str, section, out: dict) -> None:
    """Primitives of a rules file into ``out`` (a later file may redefine one)."""
    if section is None:
        return
    if not isinstance(section, dict):
        raise RulesError(f"{src}: primitives: must map primitive names to their definitions")
    for name, d in section.items():
        where = f"{src}: primitive {name!r}"
        if not isinstance(d, dict):
            raise RulesError(f"{where}: must be a mapping with postcondition and time_limit")
        _only_keys(d, ("postcondition", "time_limit", "does"), where)
        post, limit = d.get("postcondition"), d.get("time_limit")
        if not isinstance(post, str) or not post:
            raise RulesError(f"{where}: needs a postcondition (the check made after it)")
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not 0 < limit < 3600:
            raise RulesError(f"{where}: time_limit must be a number of seconds above 0, got {limit!r}")
        out[str(name)] = PrimitiveDef(str(name), post, float(limit), str(d.get("does", "")), src)


def _parse_plans(raw_plans, primitives: dict, names: dict) -> dict:
    """Plans by activity name; a later file's plan for an activity replaces an earlier one."""
    plans: dict[str, PlanDef] = {}
    for src, i, plan in raw_plans:
        where = f"{src}: plans[{i}]"
        if not isinstance(plan, dict) or not isinstance(plan.get("activity"), str):
            raise RulesError(f"{where}: a plan needs an activity")
        where = f"{src}: plan of {plan['activity']!r}"
        _only_keys(plan, ("activity", "do"), where)
        if plan["activity"] not in names:
            raise RulesError(f"{where}: {plan['activity']!r} is not an activity")
        do = plan.get("do")
        if not isinstance(do, list) or not do:
            raise RulesError(f"{where}: 'do' must list primitives")
        steps = []
        for entry in do:
            name, post = (next(iter(entry.items())) if isinstance(entry, dict) and len(entry) == 1
                          else (entry, None))
            if not isinstance(name, str) or name not in primitives:
                raise RulesError(f"{where}: unknown primitive {name!r} (known: {', '.join(primitives)})")
            if post is not None and (not isinstance(post, str) or not post):
                raise RulesError(f"{where}: {name}: the postcondition must be a name")
            steps.append((name, post or primitives[name].postcondition))
        activity = names[plan["activity"]]
        plans[activity] = PlanDef(activity, tuple(steps), src)
    return plans


_UNKNOWN_KEYS = {"patterns": {"min_duration", "not_new"}, "release": {"settle", "snap_window"},
                 "effects": None, "relations": {"on_top_of"}}
_ON_TOP_KEYS = ("gap_min", "gap_max", "inset", "max_tilt", "approach_height", "approach_inset")


def _parse_unknown(raw: list[tuple[str, object]], attributes: dict) -> UnknownDef | None:
    """The ``unknown:`` sections, merged: a later file's value of a key overrides an earlier one's,
    its ``not_new`` entries add to the earlier ones, and its ``effects`` list replaces theirs."""
    if not raw:
        return None
    vals: dict = {}
    not_new: list[NotNewDef] = []
    effects: list[EffectDef] | None = None
    for src, sec in raw:
        where = f"{src}: unknown"
        if not isinstance(sec, dict):
            raise RulesError(f"{where}: must be a mapping with {', '.join(_UNKNOWN_KEYS)}")
        for key, body in sec.items():
            if key not in _UNKNOWN_KEYS:
                raise RulesError(f"{where}: unknown key {key!r} (expected one of {', '.join(_UNKNOWN_KEYS)})")
            if key == "effects":
                effects = _parse_effects(f"{where}.effects", body)
                continue
            if not isinstance(body, dict):
                raise RulesError(f"{where}.{key}: must be a mapping")
            for k, v in body.items():
                if k not in _UNKNOWN_KEYS[key]:
                    raise RulesError(f"{where}.{key}: unknown key {k!r} "
                                     f"(expected one of {', '.join(sorted(_UNKNOWN_KEYS[key]))})")
                if k == "not_new":
                    not_new += _parse_not_new(f"{where}.patterns.not_new", src, v, attributes)
                elif k == "on_top_of":
                    if not isinstance(v, dict):
                        raise RulesError(f"{where}.relations.on_top_of: must map {', '.join(_ON_TOP_KEYS)} to numbers")
                    for kk, vv in v.items():
                        if kk not in _ON_TOP_KEYS:
                            raise RulesError(f"{where}.relations.on_top_of: unknown key {kk!r} "
                                             f"(expected one of {', '.join(_ON_TOP_KEYS)})")
                        if isinstance(vv, bool) or not isinstance(vv, (int, float)) or vv != vv:
                            raise RulesError(f"{where}.relations.on_top_of.{kk}: must be a number, got {vv!r}")
                        vals[f"on_top_of.{kk}"] = (src, float(vv))
                else:
                    vals[f"{key}.{k}"] = (src, _number(f"{where}.{key}", k, v, "number of seconds"))
    need = ["patterns.min_duration", "release.settle", "release.snap_window"] + [f"on_top_of.{k}" for k in _ON_TOP_KEYS]
    first = raw[0][0]
    missing = [k for k in need if k not in vals]
    if missing:
        raise RulesError(f"{first}: unknown: missing {', '.join(missing)}")
    if effects is None:
        raise RulesError(f"{first}: unknown: missing effects")
    v = {k: x for k, (_, x) in vals.items()}
    top = OnTopOfDef(*(v[f"on_top_of.{k}"] for k in _ON_TOP_KEYS))
    if top.gap_min > top.gap_max:
        raise RulesError(f"{vals['on_top_of.gap_min'][0]}: unknown.relations.on_top_of: gap_min ({top.gap_min:g}) "
                         f"must not be above gap_max ({top.gap_max:g})")
    if top.inset < 0 or not 0 <= top.max_tilt <= 1.5708:
        raise RulesError(f"{vals['on_top_of.inset'][0]}: unknown.relations.on_top_of: inset must be >= 0 and "
                         f"max_tilt between 0 and pi/2")
    if top.approach_height <= 0 or top.approach_inset < 0:
        raise RulesError(f"{vals['on_top_of.approach_height'][0]}: unknown.relations.on_top_of: approach_height "
                         f"must be > 0 and approach_inset >= 0")
    for e in effects:
        if e.test == "relation" and e.relation != "on_top_of":
            raise RulesError(f"{first}: unknown.effects: effect {e.name!r}: unknown relation {e.relation!r} "
                             f"(defined: on_top_of)")
    return UnknownDef(v["patterns.min_duration"], tuple(not_new), tuple(effects), v["release.settle"],
                      v["release.snap_window"], top, tuple(dict.fromkeys(src for src, _ in raw)))


def _parse_not_new(where: str, src: str, entries, attributes: dict) -> list[NotNewDef]:
    if not isinstance(entries, list):
        raise RulesError(f"{where}: must be a list of {{scope, when, why}}")
    out = []
    for i, e in enumerate(entries):
        w = f"{where}[{i}]"
        if not isinstance(e, dict):
            raise RulesError(f"{w}: must be a mapping with scope, when and why")
        _only_keys(e, ("scope", "when", "why"), w)
        scope = e.get("scope", "hand")
        if scope not in SCOPES:
            raise RulesError(f"{w}: unknown scope {scope!r} (expected hand or both)")
        why = e.get("why")
        if not isinstance(why, str) or not why.strip():
            raise RulesError(f"{w}: needs a why (what the frames are, and why they are no activity)")
        out.append(NotNewDef(scope, _pattern(w, scope, e.get("when"), attributes), why.strip(), src))
    return out


def _parse_effects(where: str, entries) -> list[EffectDef]:
    if not isinstance(entries, list) or not entries:
        raise RulesError(f"{where}: must be a list of effects, in precedence order")
    out: dict[str, EffectDef] = {}
    for i, e in enumerate(entries):
        w = f"{where}[{i}]"
        if not isinstance(e, dict) or not isinstance(e.get("name"), str) or not e["name"]:
            raise RulesError(f"{w}: an effect needs a name")
        _only_keys(e, ("name", "holds", "relation", "description"), w)
        test = e.get("holds")
        if test not in EFFECT_TESTS:
            raise RulesError(f"{w}: holds must be one of {', '.join(EFFECT_TESTS)}, got {test!r}")
        rel = e.get("relation", "")
        if (test == "relation") != bool(rel):
            raise RulesError(f"{w}: relation is given with (and only with) holds: relation")
        if e["name"] in out:
            raise RulesError(f"{w}: effect {e['name']!r} named twice")
        out[e["name"]] = EffectDef(e["name"], test, str(rel), str(e.get("description", "")).strip())
    if list(out.values())[-1].test != "otherwise":
        raise RulesError(f"{where}: the last effect must hold otherwise (every release has an effect)")
    return list(out.values())


def _check_produces(activities, unknown: UnknownDef | None) -> None:
    """Every effect an activity produces is one of the rules' effects."""
    if unknown is None:
        return
    names = [e.name for e in unknown.effects]
    for a in activities:
        for e in a.produces:
            if e not in names:
                raise RulesError(f"{a.source}: activity {a.name!r}: produces {e!r}, which is not an effect "
                                 f"of the rules (unknown.effects: {', '.join(names)})")


def _fmt(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items())
