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

from .rule_defs import (FEATURES, REQUIRED_THRESHOLDS, ROLES, SCOPES, ActivityDef, AttributeDef, PlanDef,
                        PrimitiveDef, Rules, RulesError, Thresholds)

__all__ = ["RulesError", "Thresholds", "AttributeDef", "ActivityDef", "PrimitiveDef", "PlanDef", "Rules", "load_rules",
           "parse_rules", "packaged_rules", "SCOPES", "ROLES", "FEATURES", "REQUIRED_THRESHOLDS", "packaged_rules_dir"]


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
    for src, doc in docs:
        if doc is None:
            continue
        if not isinstance(doc, dict):
            raise RulesError(f"{src}: a rules file must be a mapping with keys like "
                             "'thresholds', 'attributes', 'activities'")
        known = {"version", "thresholds", "attributes", "activities", "plans", "primitives", "learnt",
                 "report_order"}
        for key in doc:
            if key not in known:
                raise RulesError(f"{src}: unknown section {key!r} (expected one of "
                                 f"{', '.join(sorted(known))})")
        if doc.get("version", 1) != 1:
            raise RulesError(f"{src}: version {doc.get('version')!r} is not supported (expected 1)")
        for section, kind in (("thresholds", dict), ("attributes", list), ("activities", list)):
            if doc.get(section) is not None and not isinstance(doc[section], kind):
                raise RulesError(f"{src}: {section}: must be a "
                                 f"{'mapping' if kind is dict else 'list'}")
        for k, v in (doc.get("thresholds") or {}).items():
            if k not in REQUIRED_THRESHOLDS:
                raise RulesError(f"{src}: thresholds.{k}: unknown threshold (known: "
                                 f"{', '.join(REQUIRED_THRESHOLDS)})")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v < 0:
                raise RulesError(f"{src}: thresholds.{k}: must be a non-negative number, got {v!r}")
            thresholds[str(k)] = float(v)
        for i, a in enumerate(doc.get("attributes") or []):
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
            attributes[a["name"]] = AttributeDef(a["name"], tuple(scope), vals,
                                                 str(a.get("computed", "")).strip(), src)
        for i, act in enumerate(doc.get("activities") or []):
            raw_acts.append((src, i, act))
        order = doc.get("report_order")
        if order is not None:
            if not isinstance(order, list) or not all(isinstance(n, str) and n for n in order):
                raise RulesError(f"{src}: report_order: must be a list of activity names")
            report_order.extend((src, n) for n in order)
        _parse_primitives(src, doc.get("primitives"), primitives)
        if doc.get("plans") is not None:
            if not isinstance(doc["plans"], list):
                raise RulesError(f"{src}: plans: must be a list")
            raw_plans.extend((src, i, plan) for i, plan in enumerate(doc["plans"]))
        if doc.get("learnt") is not None:
            extra.setdefault("learnt", []).append((src, doc["learnt"]))
    missing = [t for t in REQUIRED_THRESHOLDS if t not in thresholds]
    if missing:
        src = docs[0][0] if docs else "rules"
        raise RulesError(f"{src}: thresholds: missing {', '.join(missing)}")
    for on, off in (("speed_on", "speed_off"), ("angular_on", "angular_off")):
        if thresholds[on] < thresholds[off]:
            raise RulesError(f"rules: thresholds.{on} ({thresholds[on]:g}) must not be below "
                             f"{off} ({thresholds[off]:g}): Moving switches on above one, off below the other")
    for scope, names in FEATURES.items():
        for n in names:
            if n not in attributes:
                raise RulesError(f"rules: attribute {n!r} is not defined (needed for {scope} activities)")
            if scope not in attributes[n].scope:
                raise RulesError(f"{attributes[n].source}: attribute {n!r}: scope must include {scope!r}")
    activities: list[ActivityDef] = []
    seen_names: dict[tuple[str, str], str] = {}
    seen_patterns: dict[tuple[str, tuple], str] = {}
    all_names: dict[str, str] = {}
    for src, i, act in raw_acts:
        where = f"{src}: activities[{i}]"
        if not isinstance(act, dict) or not isinstance(act.get("name"), str) or not act["name"]:
            raise RulesError(f"{where}: an activity needs a name")
        name = act["name"]
        where = f"{src}: activity {name!r}"
        for key in act:
            if key not in ("name", "scope", "when", "aliases", "description", "role", "colour", "min_duration",
                           "settle_floor"):
                raise RulesError(f"{where}: unknown key {key!r}")
        role = act.get("role", "action")
        if role not in ROLES:
            raise RulesError(f"{where}: role must be one of {', '.join(ROLES)}, got {role!r}")
        colour = act.get("colour", "")
        if not isinstance(colour, str) or (colour and not re.fullmatch(r"#[0-9a-fA-F]{6}", colour)):
            raise RulesError(f"{where}: colour must be written #rrggbb, got {colour!r}")
        min_duration = act.get("min_duration", 0.0)
        if (isinstance(min_duration, bool) or not isinstance(min_duration, (int, float))
                or not 0 <= min_duration < float("inf")):
            raise RulesError(f"{where}: min_duration must be a non-negative number of seconds, "
                             f"got {min_duration!r}")
        settle = act.get("settle_floor")
        if settle is not None and (isinstance(settle, bool) or not isinstance(settle, (int, float))
                                   or not 0 <= settle < float("inf")):
            raise RulesError(f"{where}: settle_floor must be a non-negative speed in m/s, got {settle!r}")
        scope = act.get("scope", "hand")
        if scope not in SCOPES:
            raise RulesError(f"{where}: unknown scope {scope!r} (expected hand or both)")
        if settle is not None and scope != "hand":
            raise RulesError(f"{where}: settle_floor is for hand movements (scope hand)")
        when = act.get("when")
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
        key = (scope, name)
        if key in seen_names:
            raise RulesError(f"{where}: defined twice in scope {scope!r} (also in {seen_names[key]})")
        seen_names[key] = src
        pkey = (scope, tuple(pairs))
        if pkey in seen_patterns:
            raise RulesError(f"{where}: same pattern as activity {seen_patterns[pkey]!r}")
        seen_patterns[pkey] = name
        aliases = act.get("aliases") or []
        if isinstance(aliases, str):
            aliases = [aliases]
        if not isinstance(aliases, list):
            raise RulesError(f"{where}: aliases must be a list of names")
        for al in aliases:
            if not isinstance(al, str) or not al:
                raise RulesError(f"{where}: aliases must be names")
            owner = all_names.get(al)
            if owner is not None and owner != name:
                raise RulesError(f"{where}: alias {al!r} is already the name of {owner!r}")
            all_names[al] = name
        if all_names.get(name, name) != name:
            raise RulesError(f"{where}: name is already an alias of {all_names[name]!r}")
        all_names[name] = name
        activities.append(ActivityDef(name, scope, tuple(pairs), tuple(aliases),
                                      str(act.get("description", "")).strip(), src, role, colour,
                                      float(min_duration), None if settle is None else float(settle)))
    # Overlapping patterns (one a specialisation of another) would make the
    # rule samples contradict each other: refuse them too.
    for scope in SCOPES:
        acts = [a for a in activities if a.scope == scope]
        feats = [attributes[n] for n in FEATURES[scope]]
        for combo in itertools.product(*(f.values for f in feats)):
            point = dict(zip(FEATURES[scope], combo))
            hits = [a for a in acts if a.matches(point)]
            if len(hits) > 1:
                raise RulesError(f"{hits[1].source}: activity {hits[1].name!r}: pattern overlaps "
                                 f"{hits[0].name!r} at {_fmt(point)}")
    order: dict[str, None] = {}
    for src, n in report_order:
        if n not in all_names:
            raise RulesError(f"{src}: report_order: {n!r} is not an activity")
        order.setdefault(all_names[n], None)
    for a in activities:
        order.setdefault(a.name, None)
    plans = _parse_plans(raw_plans, primitives, all_names)
    return Rules(Thresholds(**thresholds), tuple(attributes.values()), tuple(activities),
                 tuple(s for s, _ in docs), extra, tuple(order), primitives, plans)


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
        for key in d:
            if key not in ("postcondition", "time_limit", "does"):
                raise RulesError(f"{where}: unknown key {key!r}")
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
        for key in plan:
            if key not in ("activity", "do"):
                raise RulesError(f"{where}: unknown key {key!r}")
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


def _fmt(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items())
