"""Learning the activity model: samples from recordings, tables and the rules, then the two trees.

Samples ``(s, c(s))`` are counted per attribute code and activity
(:class:`SampleSet`); :func:`train_model` adds the rules' own patterns and
fits one tree per scope. :func:`train_from_recordings` and
:func:`train_from_table` are what ``vrdemo train`` does.

The rules' definitions govern what is learnt (:func:`governed`): a sample
whose activity is not the one the rules define for its combination of
attribute values is not learnt (it is counted as overruled), every
combination no definition covers is learnt as :data:`~.model.NO_ACTIVITY`
("unknown": the tree says no activity there), and only an activity the rules
do not define at all is learnt where the recordings show it (the door
through which new activities come in). So the tree labels every
combination as the definitions do, and ``vrdemo check`` proves it.
:func:`extend_model` does the same for a model and rules that define more
activities than the model knows.
"""
from __future__ import annotations

import os
from collections import Counter, deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from ..errors import VrdemoError
from ..records import Attributes
from ..rules import FEATURES, SCOPES, Rules
from .c45 import C45
from .cart import CartTree
from .codes import code_of, frame_codes, values_of
from .model import ALGORITHMS, NO_ACTIVITY, ActivityModel, ModelError
from .nodes import Attribute
from .persist import save_model, save_tree
from .table import read_table

__all__ = ["SampleSet", "train_model", "Training", "TrainingError", "samples_from_recordings",
           "train_from_recordings", "train_from_samples", "train_from_table", "governed", "definition_at", "extend_model",
           "unknown_codes"]


class TrainingError(VrdemoError, ValueError):
    """The inputs cannot be learnt from (one line, naming the file)."""


@dataclass
class SampleSet:
    """Weighted training samples: counts of (attribute code, activity) per scope."""
    counts: dict = field(default_factory=lambda: {s: Counter() for s in SCOPES})

    def add_frames(self, attrs: Attributes, truth: list, hands: tuple[str, ...], canonical,
                   no_activity: bool = True):
        """Count each labelled frame's (attribute code, activity).

        With ``no_activity`` (the default), frames where both hands hold
        parts but the truth names no two-hand activity are counted as
        :data:`~.model.NO_ACTIVITY`; otherwise they are not samples at all.
        """
        hand, both = frame_codes(attrs)
        hl, bl = hand.tolist(), both.tolist()
        for k, tr in enumerate(truth):
            if not tr:
                continue
            for h, name in enumerate(hands):
                lab = tr.get(name)
                if lab:
                    self.counts["hand"][(hl[k][h], canonical(lab))] += 1
            if bl[k] >= 0 and "both" in tr:
                lab = tr["both"]
                if lab:
                    self.counts["both"][(bl[k], canonical(lab))] += 1
                elif no_activity:
                    self.counts["both"][(bl[k], NO_ACTIVITY)] += 1

    def add_rules(self, rules: Rules, weight: float):
        """Count each of the rules' own patterns with ``weight``, and every
        combination no definition covers as :data:`~.model.NO_ACTIVITY`."""
        for scope in SCOPES:
            for values, act in rules.samples(scope):
                self.counts[scope][(code_of(scope, values), act)] += weight
            for code in unknown_codes(scope, rules):
                self.counts[scope][(code, NO_ACTIVITY)] += weight

    def update(self, other: "SampleSet") -> "SampleSet":
        """Add ``other``'s counts to these (the samples of several recordings counted apart, then
        together: what is learnt from them does not depend on the order they are added in)."""
        for scope, counts in other.counts.items():
            self.counts.setdefault(scope, Counter()).update(counts)
        return self

    def total(self, scope: str) -> float:
        """The total weight of a scope's samples."""
        return float(sum(self.counts[scope].values()))

    def activities(self) -> set:
        """Every activity the samples name."""
        return {act for scope in self.counts for (_, act) in self.counts[scope]}


def definition_at(scope: str, code: int, rules: Rules) -> str | None:
    """The activity the rules define for an attribute code (``None``: no definition covers it)."""
    values = values_of(scope, code, rules)
    return next((a.name for a in rules.activities_for(scope) if a.matches(values)), None)


def unknown_codes(scope: str, rules: Rules) -> list[int]:
    """The attribute codes of ``scope`` no definition covers (the tree says no activity there)."""
    return [code for code in range(1 << len(FEATURES[scope]))
            if definition_at(scope, code, rules) is None]


def governed(samples: SampleSet, rules: Rules) -> tuple[SampleSet, dict]:
    """The samples the definitions allow, and how many of each scope they overruled.

    A sample is kept when its activity is the one defined for its
    combination, or is :data:`~.model.NO_ACTIVITY` where no definition
    covers it, or names an activity the rules do not define; any other is
    dropped and counted: ``{scope: {(code, activity): weight}}``.
    """
    defined = set(rules.activity_names())
    kept = SampleSet()
    overruled: dict = {s: Counter() for s in SCOPES}
    for scope in SCOPES:
        for (code, act), n in samples.counts[scope].items():
            d = definition_at(scope, code, rules)
            if act == d or (d is None and (act == NO_ACTIVITY or act not in defined)):
                kept.counts[scope][(code, act)] += n
            else:
                overruled[scope][(code, act)] += n
    return kept, overruled


def _attributes_for(scope: str, rules: Rules) -> list[Attribute]:
    return [Attribute(f.name, "nominal", f.values) for f in rules.features(scope)]


def train_model(rules: Rules, samples: SampleSet | None = None, *, algorithm: str = "c45",
                rule_weight: float | None = None, confidence: float = 0.25, min_leaf: int = 2,
                seed: int = 0, info: dict | None = None) -> ActivityModel:
    """Learn both trees from ``samples`` (as :func:`governed` keeps them) plus the rules' own patterns.

    The rules' samples keep every defined activity reachable however few
    frames a recording has of it, and every combination no definition covers
    unknown; ``rule_weight`` is their weight each (default: 2 * min_leaf, so
    C4.5's minimum leaf size cannot prune a rule away when recordings have
    none of that pattern). ``info["overruled"]`` counts, per scope, the
    sample weight the definitions overruled.
    """
    if algorithm not in ALGORITHMS:
        raise ModelError(f"unknown algorithm {algorithm!r} (expected {', '.join(ALGORITHMS)})")
    ss, overruled = governed(samples, rules) if samples else (SampleSet(), {})
    ss.add_rules(rules, float(rule_weight if rule_weight is not None else 2 * min_leaf))
    trees = {}
    for scope in SCOPES:
        items = sorted(ss.counts[scope].items())
        if not items:
            trees[scope] = None
            continue
        rows = [[values_of(scope, code, rules)[f] for f in FEATURES[scope]]
                for (code, _), _ in items]
        y = [act for (_, act), _ in items]
        w = [float(c) for _, c in items]
        attrs = _attributes_for(scope, rules)
        if algorithm == "c45":
            tree = C45(confidence=confidence, min_leaf=min_leaf).fit(rows, y, attrs, weights=w)
        else:
            tree = CartTree(seed).fit(rows, y, attrs, weights=w)
        trees[scope] = tree
    info = dict(info or {})
    info.setdefault("samples", {s: ss.total(s) for s in SCOPES})
    info.setdefault("rules", [Path(src).name for src in rules.sources])
    info.setdefault("overruled", {s: float(sum(overruled.get(s, Counter()).values())) for s in SCOPES})
    return ActivityModel(trees, algorithm, rules, info)


def extend_model(model: ActivityModel, rules: Rules | None = None) -> tuple[ActivityModel, tuple]:
    """The model, relearnt where it labels a defined combination otherwise than its definition.

    Returns ``(model, activities)``: ``activities`` names the definitions
    the model did not follow (empty: the model is returned as it is). The
    relearnt model keeps the old one's label on every combination no
    definition covers and takes the definition's elsewhere (samples: one a
    combination, weighted as :func:`train_model` weights the rules').
    """
    rules = rules or model.rules
    missed: dict[str, None] = {}
    for scope in SCOPES:
        for code, lab in enumerate(model.tables[scope]):
            d = definition_at(scope, code, rules)
            if d is not None and lab != d:
                missed.setdefault(d, None)
    if not missed:
        return model, ()
    ss = SampleSet()
    for scope in SCOPES:
        for code, lab in enumerate(model.tables[scope]):
            if definition_at(scope, code, rules) is None and lab is not None:
                ss.counts[scope][(code, lab)] += 4.0
    info = dict(model.info)
    info["extended_for"] = list(missed)
    return train_model(rules, ss, algorithm=model.algorithm, info=info), tuple(missed)


@dataclass(frozen=True)
class Training:
    """What a training run learnt.

    Attributes
    ----------
    model : ActivityModel or C45
        The activity model; a lone C4.5 tree when a table has other
        attributes than the model's.
    frames : int
        Frames read from recordings (0 for a table).
    new_activities : tuple of str
        Activities the truth names that the rules do not define (they are
        learnt as classes of their own).
    """
    model: object
    frames: int = 0
    new_activities: tuple = ()

    def save(self, path: str | os.PathLike) -> None:
        """Write the model (:func:`~.persist.save_model`) or the lone tree (:func:`~.persist.save_tree`)."""
        if isinstance(self.model, ActivityModel):
            save_model(self.model, path)
        else:
            save_tree(self.model, path)


def samples_from_recordings(paths: Sequence, rules: Rules, *, no_activity: bool = True,
                            allow_truncated: bool = False, skip_bad_frames: bool = False):
    """Count the labelled frames of recordings; returns ``(SampleSet, frames read)``.

    Raises :class:`TrainingError` for a recording without ``truth`` labels.
    """
    from ..attributes import compute_attributes
    from ..recording import open_recording
    samples = SampleSet()
    frames = 0
    for path in paths:
        rec = open_recording(path, allow_truncated=allow_truncated, skip_bad_frames=skip_bad_frames)
        truths: deque = deque()

        def chunks():
            for c in rec.chunks():
                truths.append(c.truth)
                yield c

        n_truth = 0
        for a in compute_attributes(rec.header, chunks(), rules.thresholds):
            tr = truths.popleft()
            n_truth += sum(1 for x in tr if x)
            samples.add_frames(a, tr, rec.header.hands, rules.name_of, no_activity=no_activity)
        if n_truth == 0:
            raise TrainingError(f"{path}: has no `truth` labels to learn from")
        frames += rec.report.frames
    return samples, frames


def train_from_recordings(paths: Sequence, rules: Rules, *, algorithm: str = "c45",
                          no_activity: bool = True, allow_truncated: bool = False,
                          skip_bad_frames: bool = False, info: dict | None = None) -> Training:
    """Learn the activity model from labelled recordings (and the rules' patterns).

    ``info`` is kept in the model (default ``{"recordings": paths}``), with
    the number of frames read.
    """
    samples, frames = samples_from_recordings(paths, rules, no_activity=no_activity,
                                              allow_truncated=allow_truncated,
                                              skip_bad_frames=skip_bad_frames)
    info = dict(info) if info is not None else {"recordings": [str(p) for p in paths]}
    return train_from_samples(samples, frames, rules, algorithm=algorithm, info=info)


def train_from_samples(samples: SampleSet, frames: int, rules: Rules, *, algorithm: str = "c45",
                       info: dict | None = None) -> Training:
    """Learn the activity model from samples already counted (:func:`samples_from_recordings`, or
    several recordings' samples counted apart and added with :meth:`SampleSet.update`).

    ``info`` is kept in the model, with the number of frames read.
    """
    new = sorted(samples.activities() - set(rules.activity_names()) - {NO_ACTIVITY})
    info = dict(info or {})
    info["frames"] = frames
    model = train_model(rules, samples, algorithm=algorithm, info=info)
    return Training(model, frames, tuple(new))


def train_from_table(path: str | os.PathLike, rules: Rules, *, algorithm: str = "c45",
                     class_column: str | None = None) -> Training:
    """Learn from a labelled table (CSV or ARFF), as Weka's J48 would.

    A table whose columns are one scope's attributes adds its rows to that
    scope's samples and gives an activity model; any other table gives a
    lone C4.5 tree of its own attributes, its classes in the table's order
    (an ARFF file's declaration, a CSV file's first appearance), so that a
    tie or an empty leaf goes to the first class as in J48.
    """
    attributes, rows, y, klass = read_table(path, class_column=class_column, return_class_attribute=True)
    names = {a.name for a in attributes}
    scope = next((s for s, f in FEATURES.items() if set(f) == names), None)
    if scope is None:
        if algorithm != "c45":
            raise TrainingError("a table of other attributes than the activity model's is learnt "
                                "with C4.5 only (--algorithm c45)")
        # the classes in their declared order: J48 gives ties and empty leaves to the first
        return Training(C45().fit(rows, y, attributes, classes=klass.values))
    ss = SampleSet()
    order = [a.name for a in attributes]
    for k, (r, lab) in enumerate(zip(rows, y)):
        vals = dict(zip(order, r))
        for name, v in vals.items():
            if v not in rules.attribute(name).values:
                raise TrainingError(f"{path}: row {k + 1}: {name} = {v!r} is not one of "
                                    f"{', '.join(rules.attribute(name).values)}")
        ss.counts[scope][(code_of(scope, vals), rules.name_of(lab))] += 1
    return Training(train_model(rules, ss, algorithm=algorithm, info={"tables": [str(path)]}))
