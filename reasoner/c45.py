"""Quinlan's C4.5 decision tree, following Weka's J48 with its default options.

The learner reproduces the behaviour of J48 (``-C 0.25 -M 2``) closely enough
that the printed trees are identical on Weka's textbook data sets:

* information gain ratio, restricted to attributes whose information gain is at
  least the average gain of the candidate attributes (minus ``1e-3``);
* multiway splits on nominal attributes (one branch per declared value; empty
  branches become leaves labelled with the parent's majority class);
* binary splits ``x <= t`` / ``x > t`` on numeric attributes, with C4.5 release
  8's MDL correction ``log2(#candidate thresholds) / |D|`` of the gain, a
  minimum branch size of ``min(25, max(min_leaf, 0.1 * |known| / #classes))``
  and the threshold moved to the largest training value not above the
  midpoint;
* missing values handled as fractional samples: the gain is computed on the
  known values and scaled by the known fraction, the split information counts
  the unknowns as an extra branch, and a sample with a missing value goes down
  every branch with a weight proportional to the branch sizes (in training
  and in prediction);
* collapsing of subtrees that do not reduce the training error, then
  error-based pruning with the upper confidence bound of Weka's
  ``Stats.addErrs`` (confidence 0.25) including subtree raising.

Numerical tolerances follow Weka's ``Utils`` helpers (``1e-6``).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["Attribute", "Node", "Path", "C45", "add_errs"]

_SMALL = 1e-6
_LN2 = math.log(2.0)


# ---------------------------------------------------------------------------
# public records
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Attribute:
    """Description of one input column.

    Parameters
    ----------
    name : str
        Column name, used when printing the tree.
    kind : {"nominal", "numeric"}
        Attribute type.
    values : tuple of str
        The nominal domain in declaration order (empty for numeric
        attributes).  The order decides the order of the branches.
    """

    name: str
    kind: str
    values: tuple = ()

    def __post_init__(self) -> None:
        if self.kind not in ("nominal", "numeric"):
            raise ValueError(f"attribute {self.name!r}: kind must be 'nominal' or 'numeric', got {self.kind!r}")
        object.__setattr__(self, "values", tuple(str(v) for v in self.values))
        if self.kind == "numeric" and self.values:
            raise ValueError(f"attribute {self.name!r}: a numeric attribute has no values")
        if len(set(self.values)) != len(self.values):
            raise ValueError(f"attribute {self.name!r}: duplicate nominal values")


@dataclass
class Node:
    """One node of a fitted tree.

    Attributes
    ----------
    attribute : str or None
        Name of the tested attribute; ``None`` at a leaf.
    kind : str or None
        ``"nominal"`` or ``"numeric"`` for an inner node, ``None`` at a leaf.
    threshold : float or None
        Split value of a numeric test.
    children : dict
        Nominal value -> child, or ``"<="`` / ``">"`` -> child.
    label : str
        Majority class (for an empty leaf: the parent's majority class).
    n : float
        Training weight that reached the node.
    errors : float
        Training weight at the node not of class ``label``.
    dist : dict
        Class -> training weight.
    """

    attribute: str | None
    kind: str | None
    threshold: float | None
    children: dict
    label: str
    n: float
    errors: float
    dist: dict

    @property
    def is_leaf(self) -> bool:
        """``True`` when the node has no test."""
        return self.attribute is None


@dataclass(frozen=True)
class Path:
    """A root-to-leaf path.

    Attributes
    ----------
    conditions : tuple of (str, str, object)
        ``(attribute, op, value)`` with ``op`` one of ``"=="``, ``"<="``,
        ``">"``.
    label : str
        Class predicted at the leaf.
    n : float
        Training weight of the leaf.
    errors : float
        Misclassified training weight of the leaf.
    """

    conditions: tuple
    label: str
    n: float
    errors: float


# ---------------------------------------------------------------------------
# numerical helpers (Weka semantics)
# ---------------------------------------------------------------------------


def _eq(a: float, b: float) -> bool:
    return a == b or abs(a - b) < _SMALL


def _gr(a: float, b: float) -> bool:
    return a - b > _SMALL


def _sm(a: float, b: float) -> bool:
    return a - b < -_SMALL


def _sm_or_eq(a: float, b: float) -> bool:
    return a - b < _SMALL or a <= b


def _gr_or_eq(a: float, b: float) -> bool:
    return b - a < _SMALL or a >= b


def _max_index(values: Iterable[float]) -> int:
    """First index whose value exceeds every earlier one by more than 1e-6."""
    best, idx = 0.0, 0
    for i, v in enumerate(values):
        if _gr(v, best):
            best, idx = v, i
    return idx


def _lnf(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    safe = np.where(x > 0, x, 1.0)
    return np.where(x > 0, x * np.log(safe), 0.0)


def _lnf1(x: float) -> float:
    return x * math.log(x) if x > 0 else 0.0


def _old_ent(per_class: np.ndarray) -> float:
    """Weighted entropy (bits * weight) of a class distribution."""
    return (_lnf1(float(per_class.sum())) - float(_lnf(per_class).sum())) / _LN2


def _new_ent(bags: np.ndarray) -> float:
    """Weighted entropy after the split, ``bags`` is (n_bags, n_classes)."""
    return -(float(_lnf(bags).sum()) - float(_lnf(bags.sum(axis=1)).sum())) / _LN2


def _split_ent(per_bag: np.ndarray, total: float) -> float:
    known = float(per_bag.sum())
    if not _gr(known, 0.0):
        return 0.0
    value = -float(_lnf(per_bag).sum()) - _lnf1(total - known) + _lnf1(total)
    return value / _LN2


def _info_gain(bags: np.ndarray, total: float, old_ent: float | None = None) -> float:
    known = float(bags.sum())
    if old_ent is None:
        old_ent = _old_ent(bags.sum(axis=0))
    numerator = old_ent - _new_ent(bags)
    if _eq(numerator, 0.0):
        return 0.0
    numerator *= 1.0 - (total - known) / total
    if _eq(numerator, 0.0):
        return 0.0
    return numerator / known


def _gain_ratio(per_bag: np.ndarray, total: float, gain: float) -> float:
    denominator = _split_ent(per_bag, total)
    if _eq(denominator, 0.0):
        return 0.0
    return gain / (denominator / total)


def add_errs(n: float, e: float, cf: float = 0.25) -> float:
    """Pessimistic number of extra errors at a node (Weka ``Stats.addErrs``).

    Parameters
    ----------
    n : float
        Training weight at the node.
    e : float
        Observed (weighted) errors.
    cf : float
        Confidence factor.

    Returns
    -------
    float
        Upper confidence bound of the error count minus ``e``.
    """
    if cf > 0.5:
        return 0.0
    if e < 1:
        base = n * (1 - math.pow(cf, 1 / n))
        if e == 0:
            return base
        return base + e * (add_errs(n, 1, cf) - base)
    if e + 0.5 >= n:
        return max(n - e, 0.0)
    z = statistics.NormalDist().inv_cdf(1 - cf)
    f = (e + 0.5) / n
    r = (f + (z * z) / (2 * n) + z * math.sqrt((f / n) - (f * f / n) + (z * z / (4 * n * n)))) / (1 + (z * z) / n)
    return (r * n) - e


def _java_double(x: float) -> str:
    """``Double.toString`` of a value already rounded to two decimals."""
    if x == 0:
        return "0.0"
    if 1e-3 <= abs(x) < 1e7:
        s = repr(float(x))
        return s if ("." in s or "e" in s) else s + ".0"
    mant, exp = f"{x:.16e}".split("e")
    mant = repr(float(mant))
    return f"{mant}E{int(exp)}"


def _round2(x: float) -> float:
    return math.floor(x * 100.0 + 0.5) / 100.0


def _weka_num(x: float, digits: int = 6) -> str:
    """Weka ``Utils.doubleToString(x, 6)``: round, drop trailing zeros."""
    scaled = x * 10.0 ** digits
    p = int(scaled + 0.5) if scaled > 0 else -int(abs(scaled) + 0.5)
    sign = "-" if p < 0 else ""
    s = str(abs(p)).rjust(digits + 1, "0")
    whole, frac = s[:-digits], s[-digits:].rstrip("0")
    return sign + whole + ("." + frac if frac else "")


# ---------------------------------------------------------------------------
# internal tree used while growing and pruning
# ---------------------------------------------------------------------------


class _Split:
    __slots__ = ("att", "numeric", "n_bags", "threshold", "bags")

    def __init__(self, att: int, numeric: bool, n_bags: int, threshold: float | None, bags: np.ndarray):
        self.att = att
        self.numeric = numeric
        self.n_bags = n_bags
        self.threshold = threshold
        self.bags = bags


class _T:
    __slots__ = ("split", "sons", "idx", "w", "cnt", "dist", "empty")

    def __init__(self, idx, w, cnt):
        self.split: _Split | None = None
        self.sons: list[_T] = []
        self.idx, self.w, self.cnt = idx, w, cnt
        self.dist: np.ndarray | None = None
        self.empty = False


class _Grower:
    """Holds the encoded training data and implements J48's steps."""

    def __init__(self, X, Y, K, attributes, min_leaf, cf, prune, raising, all_count):
        self.X, self.Y, self.K = X, Y, K
        self.atts = attributes
        self.numeric = [a.kind == "numeric" for a in attributes]
        self.n_values = [len(a.values) if a.kind == "nominal" else 2 for a in attributes]
        self.min_leaf = float(min_leaf)
        self.cf = float(np.float32(cf))
        self.do_prune, self.raising = prune, raising
        self.all_count = all_count
        # Weka: "multiVal" is true only if every attribute is nominal with many values.
        self.multi_val = all((not num) and not _sm(nv, 0.3 * all_count)
                             for num, nv in zip(self.numeric, self.n_values))
        self.all_values = {}
        for a, num in enumerate(self.numeric):
            if num:
                col = X[:, a]
                self.all_values[a] = np.unique(col[~np.isnan(col)])

    # -- distributions -------------------------------------------------
    def class_dist(self, idx, w) -> np.ndarray:
        return np.bincount(self.Y[idx], weights=w, minlength=self.K).astype(float)

    def which(self, split: _Split, idx) -> np.ndarray:
        v = self.X[idx, split.att]
        miss = np.isnan(v)
        if split.numeric:
            sub = np.where(v - split.threshold < _SMALL, 0, 1)
        else:
            sub = np.where(miss, 0, v).astype(int)
        sub[miss] = -1
        return sub

    def distribution(self, split: _Split, idx, w, sub=None) -> np.ndarray:
        """Known samples in their bags, unknown ones spread proportionally."""
        if sub is None:
            sub = self.which(split, idx)
        known = sub >= 0
        y = self.Y[idx]
        K = self.K
        bags = np.bincount(sub[known] * K + y[known], weights=w[known],
                           minlength=split.n_bags * K).astype(float).reshape(split.n_bags, K)
        if not known.all():
            per_bag = bags.sum(axis=1)
            tot = per_bag.sum()
            probs = np.full(split.n_bags, 1.0 / split.n_bags) if _eq(tot, 0.0) else per_bag / tot
            unknown = np.bincount(y[~known], weights=w[~known], minlength=K)
            bags = bags + np.outer(probs, unknown)
        return bags

    def split_data(self, split: _Split, bags: np.ndarray, idx, w, cnt, sub=None):
        if sub is None:
            sub = self.which(split, idx)
        miss = sub < 0
        per_bag = bags.sum(axis=1)
        total = per_bag.sum()
        frac = per_bag / total if total > 0 else np.full(split.n_bags, 1.0 / split.n_bags)
        any_miss = bool(miss.any())
        parts = []
        for j in range(split.n_bags):
            sel = sub == j
            if any_miss and _gr(frac[j], 0.0):
                parts.append((np.concatenate([idx[sel], idx[miss]]),
                              np.concatenate([w[sel], w[miss] * frac[j]]),
                              np.concatenate([cnt[sel], cnt[miss]])))
            else:
                parts.append((idx[sel], w[sel], cnt[sel]))
        return parts

    # -- model selection (C45ModelSelection + C45Split) ----------------
    def _nominal(self, a, idx, w, y, total):
        nv = self.n_values[a]
        v = self.X[idx, a]
        known = ~np.isnan(v)
        K = self.K
        codes = v[known].astype(int)
        bags = np.bincount(codes * K + y[known], weights=w[known],
                           minlength=nv * K).astype(float).reshape(nv, K)
        per_bag = bags.sum(axis=1)
        if sum(1 for b in per_bag if _gr_or_eq(b, self.min_leaf)) <= 1:
            return None
        gain = _info_gain(bags, total)
        ratio = _gain_ratio(per_bag, total, gain)
        return gain, ratio, None

    def _numeric(self, a, idx, w, cnt, y, total):
        v = self.X[idx, a]
        known = ~np.isnan(v)
        vk = v[known]
        order = np.argsort(vk, kind="stable")
        vs = vk[order]
        ws = w[known][order]
        ys = y[known][order]
        n_known_w = float(ws.sum())
        min_split = 0.1 * n_known_w / self.K
        if _sm_or_eq(min_split, self.min_leaf):
            min_split = self.min_leaf
        elif _gr(min_split, 25):
            min_split = 25.0
        if _sm(float(cnt[known].sum()), 2 * min_split):
            return None
        if len(vs) < 2:
            return None
        onehot = np.zeros((len(vs), self.K))
        onehot[np.arange(len(vs)), ys] = ws
        cum = np.cumsum(onehot, axis=0)
        class_tot = cum[-1]
        # candidate boundaries: between positions p-1 and p
        pos = np.nonzero(vs[:-1] + 1e-5 < vs[1:])[0] + 1
        if len(pos) == 0:
            return None
        left = cum[pos - 1]
        right = class_tot - left
        lw, rw = left.sum(axis=1), right.sum(axis=1)
        ok = ((min_split - lw < _SMALL) | (lw >= min_split)) & ((min_split - rw < _SMALL) | (rw >= min_split))
        m_index = int(ok.sum())
        if m_index == 0:
            return None
        old_ent = _old_ent(class_tot)
        lp, rp = left[ok], right[ok]
        new_ent = -((_lnf(lp).sum(axis=1) + _lnf(rp).sum(axis=1)) - (_lnf(lw[ok]) + _lnf(rw[ok]))) / _LN2
        numer = old_ent - new_ent
        unknown_rate = (total - n_known_w) / total
        gains = np.where(np.abs(numer) < _SMALL, 0.0, numer * (1.0 - unknown_rate))
        gains = np.where(np.abs(gains) < _SMALL, 0.0, gains / n_known_w)
        best, split_index = 0.0, -1
        for g, p in zip(gains.tolist(), pos[ok].tolist()):
            if _gr(g, best):
                best, split_index = g, p - 1
        gain = best - math.log2(m_index) / total
        if _sm_or_eq(gain, 0.0):
            return None
        point = (vs[split_index + 1] + vs[split_index]) / 2.0
        if point == vs[split_index + 1]:
            point = vs[split_index]
        bag_left = cum[split_index]
        bags = np.vstack([bag_left, class_tot - bag_left])
        ratio = _gain_ratio(bags.sum(axis=1), total, gain)
        return gain, ratio, float(point)

    def select(self, idx, w, cnt) -> _Split | None:
        dist = self.class_dist(idx, w)
        total = float(dist.sum())
        if _sm(total, 2 * self.min_leaf) or _eq(total, float(dist[_max_index(dist)])):
            return None
        y = self.Y[idx]
        models = []
        avg_gain, valid = 0.0, 0
        for a in range(len(self.atts)):
            if self.numeric[a]:
                res = self._numeric(a, idx, w, cnt, y, total)
            else:
                res = self._nominal(a, idx, w, y, total)
            models.append(res)
            if res is not None:
                if self.numeric[a] or self.multi_val or _sm(self.n_values[a], 0.3 * self.all_count):
                    avg_gain += res[0]
                    valid += 1
        if valid == 0:
            return None
        avg_gain /= valid
        best, best_ratio = None, 0.0
        for a, res in enumerate(models):
            if res is not None and res[0] >= avg_gain - 1e-3 and _gr(res[1], best_ratio):
                best, best_ratio = a, res[1]
        if best is None or _eq(best_ratio, 0.0):
            return None
        threshold = models[best][2]
        if self.numeric[best]:
            vals = self.all_values[best]
            below = vals[(vals - threshold < _SMALL) | (vals <= threshold)]
            threshold = float(below.max()) if len(below) else threshold
        split = _Split(best, self.numeric[best], self.n_values[best], threshold, None)
        split.bags = self.distribution(split, idx, w)
        return split

    # -- growing -------------------------------------------------------
    def build(self, idx, w, cnt) -> _T:
        t = _T(idx, w, cnt)
        split = self.select(idx, w, cnt)
        if split is None:
            t.dist = self.class_dist(idx, w)
            t.empty = _eq(float(w.sum()), 0.0)
            return t
        t.split = split
        t.sons = [self.build(*part) for part in self.split_data(split, split.bags, idx, w, cnt)]
        return t

    # -- collapsing and pruning (C45PruneableClassifierTree) -----------
    @staticmethod
    def incorrect(dist: np.ndarray) -> float:
        return float(dist.sum() - dist[_max_index(dist)])

    def make_leaf(self, t: _T) -> None:
        t.dist = t.split.bags.sum(axis=0)
        t.split, t.sons = None, []

    def training_errors(self, t: _T) -> float:
        if t.split is None:
            return self.incorrect(t.dist)
        return sum(self.training_errors(s) for s in t.sons)

    def collapse(self, t: _T) -> None:
        if t.split is None:
            return
        if self.training_errors(t) >= self.incorrect(t.split.bags.sum(axis=0)) - 1e-3:
            self.make_leaf(t)
        else:
            for s in t.sons:
                self.collapse(s)

    def est_errors_dist(self, dist: np.ndarray) -> float:
        total = float(dist.sum())
        if _eq(total, 0.0):
            return 0.0
        e = self.incorrect(dist)
        return e + add_errs(total, e, self.cf)

    def est_errors(self, t: _T) -> float:
        if t.split is None:
            return self.est_errors_dist(t.dist)
        return sum(self.est_errors(s) for s in t.sons)

    def est_errors_branch(self, t: _T, idx, w, cnt) -> float:
        if t.split is None:
            return self.est_errors_dist(self.class_dist(idx, w))
        sub = self.which(t.split, idx)
        bags = self.distribution(t.split, idx, w, sub)
        parts = self.split_data(t.split, bags, idx, w, cnt, sub)
        return sum(self.est_errors_branch(s, *p) for s, p in zip(t.sons, parts))

    def new_distribution(self, t: _T, idx, w, cnt) -> None:
        t.idx, t.w, t.cnt = idx, w, cnt
        if t.split is None:
            t.dist = self.class_dist(idx, w)
            if not _eq(float(w.sum()), 0.0):
                t.empty = False
            return
        sub = self.which(t.split, idx)
        t.split.bags = self.distribution(t.split, idx, w, sub)
        for s, p in zip(t.sons, self.split_data(t.split, t.split.bags, idx, w, cnt, sub)):
            self.new_distribution(s, *p)

    def prune(self, t: _T) -> None:
        if t.split is None:
            return
        for s in t.sons:
            self.prune(s)
        per_bag = t.split.bags.sum(axis=1)
        largest, best = -1, 0.0
        for i, b in enumerate(per_bag):
            if _gr_or_eq(b, best):
                best, largest = b, i
        if self.raising:
            err_largest = self.est_errors_branch(t.sons[largest], t.idx, t.w, t.cnt)
        else:
            err_largest = float("inf")
        err_leaf = self.est_errors_dist(t.split.bags.sum(axis=0))
        err_tree = self.est_errors(t)
        if _sm_or_eq(err_leaf, err_tree + 0.1) and _sm_or_eq(err_leaf, err_largest + 0.1):
            self.make_leaf(t)
            return
        if _sm_or_eq(err_largest, err_tree + 0.1):
            son = t.sons[largest]
            t.split, t.sons = son.split, son.sons
            if son.split is None:
                t.dist = son.dist
            self.new_distribution(t, t.idx, t.w, t.cnt)
            self.prune(t)


# ---------------------------------------------------------------------------
# the estimator
# ---------------------------------------------------------------------------


def _is_missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and v != v) or (isinstance(v, str) and v in ("", "?"))


class C45:
    """C4.5 decision tree (Weka J48 defaults).

    Parameters
    ----------
    confidence : float, default 0.25
        Confidence factor of error-based pruning (J48 ``-C``).
    min_leaf : int, default 2
        Minimum weight of at least two branches of a split (J48 ``-M``).
    prune : bool, default True
        Collapse and prune the grown tree (``False`` is J48 ``-U``).
    subtree_raising : bool, default True
        Allow a node to be replaced by its largest branch while pruning.
    collapse : bool, default True
        Before pruning, replace subtrees that do not lower the training error
        by a leaf.  J48 does this even with ``-U`` (``prune=False``).

    Attributes
    ----------
    tree_ : Node
        Root of the fitted tree.
    classes_ : list of str
        Class labels; their order breaks ties (first wins) like Weka.
    attributes_ : list of Attribute
        The attributes the tree was trained on.

    Notes
    -----
    Missing values (``None``, ``NaN``, ``"?"`` or ``""``; also a nominal value
    outside the domain at prediction time) are handled as in C4.5:
    :meth:`predict_proba_one` sends the row down every branch with the
    branch's share of the training weight and adds the leaf distributions.
    The compiled predictor of :meth:`compile` tests known values with plain
    ``if``/``else`` and falls back to the same weighted combination as soon as
    a tested value is missing, so it agrees with :meth:`predict_one` on every
    row.

    Examples
    --------
    >>> from vrdemo.reasoner.c45 import C45, Attribute
    >>> clf = C45().fit([[1.0], [2.0], [3.0], [10.0], [11.0], [12.0]],
    ...                 ["a", "a", "a", "b", "b", "b"], [Attribute("x", "numeric")])
    >>> print(clf.to_text().splitlines()[0])
    x <= 3: a (3.0)
    >>> clf.predict_one([2.5])
    'a'
    """

    def __init__(self, confidence: float = 0.25, min_leaf: int = 2, prune: bool = True,
                 subtree_raising: bool = True, collapse: bool = True):
        self.confidence = confidence
        self.collapse = collapse
        self.min_leaf = min_leaf
        self.prune = prune
        self.subtree_raising = subtree_raising

    # -- fitting -------------------------------------------------------
    def fit(self, rows: Sequence[Sequence[Any]], y: Sequence[Any], attributes: Sequence[Attribute],
            weights: Sequence[float] | None = None, classes: Sequence[str] | None = None) -> "C45":
        """Grow (and by default prune) the tree.

        Parameters
        ----------
        rows : sequence of sequences
            One value per attribute: ``str`` for nominal, number for numeric,
            ``None`` (or NaN / ``"?"``) for missing.
        y : sequence of str
            Class label of each row.
        attributes : sequence of Attribute
            Column descriptions, in row order.
        weights : sequence of float, optional
            Per-row weight; a row of weight ``k`` counts like ``k`` copies.
        classes : sequence of str, optional
            Class domain in order (ties go to the earlier class, as in Weka
            where it is the declared order).  Default: sorted labels of ``y``.

        Returns
        -------
        C45
            ``self``.
        """
        attributes = list(attributes)
        rows = list(rows)
        y = [str(v) for v in y]
        if len(rows) != len(y):
            raise ValueError(f"{len(rows)} rows but {len(y)} labels")
        if not rows:
            raise ValueError("cannot fit a tree on no rows")
        if classes is None:
            classes = sorted(set(y))
        classes = [str(c) for c in classes]
        cindex = {c: i for i, c in enumerate(classes)}
        try:
            Y = np.array([cindex[v] for v in y], dtype=np.int64)
        except KeyError as exc:
            raise ValueError(f"label {exc.args[0]!r} is not among classes {classes}") from None
        X = self._encode(rows, attributes)
        if weights is None:
            w = np.ones(len(rows))
        else:
            w = np.asarray(weights, dtype=float)
            if w.shape != (len(rows),) or (w < 0).any() or not np.isfinite(w).all():
                raise ValueError("weights must be one finite non-negative number per row")
            if not w.sum() > 0:
                raise ValueError("the total weight must be positive")
        grower = _Grower(X, Y, len(classes), attributes, self.min_leaf, self.confidence,
                         self.prune, self.subtree_raising, float(w.sum()))
        root = grower.build(np.arange(len(rows)), w, w.copy())
        if self.collapse:
            grower.collapse(root)
        if self.prune:
            grower.prune(root)
        self.classes_ = classes
        self.attributes_ = attributes
        self.tree_ = self._export(root, None, None)
        return self

    @staticmethod
    def _encode(rows, attributes) -> np.ndarray:
        X = np.full((len(rows), len(attributes)), np.nan)
        lookups = [{v: i for i, v in enumerate(a.values)} for a in attributes]
        for r, row in enumerate(rows):
            if len(row) != len(attributes):
                raise ValueError(f"row {r}: {len(row)} values for {len(attributes)} attributes")
            for a, (att, v) in enumerate(zip(attributes, row)):
                if _is_missing(v):
                    continue
                if att.kind == "numeric":
                    try:
                        X[r, a] = float(v)
                    except (TypeError, ValueError):
                        raise ValueError(f"row {r}, attribute {att.name!r}: {v!r} is not a number") from None
                else:
                    code = lookups[a].get(str(v))
                    if code is None:
                        raise ValueError(f"row {r}, attribute {att.name!r}: {v!r} not in {att.values}")
                    X[r, a] = code
        return X

    def _export(self, t: _T, bag: np.ndarray | None, parent: np.ndarray | None) -> Node:
        """Convert the internal tree; a leaf takes its counts from the parent's bag
        (as Weka prints them), an inner node from its own split distribution."""
        if t.split is None:
            dist = t.dist if bag is None else bag
        else:
            dist = t.split.bags.sum(axis=0)
        total = float(dist.sum())
        if _gr(total, 0.0) or parent is None:
            k = _max_index(dist)
        else:
            k = _max_index(parent)
        errors = float(total - dist[k]) if _gr(total, 0.0) else 0.0
        node = Node(None, None, None, {}, self.classes_[k], total, max(errors, 0.0),
                    {c: float(v) for c, v in zip(self.classes_, dist)})
        if t.split is not None:
            att = self.attributes_[t.split.att]
            node.attribute, node.kind = att.name, att.kind
            keys = ("<=", ">") if att.kind == "numeric" else att.values
            if att.kind == "numeric":
                node.threshold = float(t.split.threshold)
            for key, son, row in zip(keys, t.sons, t.split.bags):
                node.children[key] = self._export(son, row, dist)
        return node

    # -- prediction ----------------------------------------------------
    def _check(self) -> None:
        if not hasattr(self, "tree_"):
            raise RuntimeError("this C45 instance is not fitted yet")

    def predict_proba_one(self, row: Sequence[Any]) -> dict:
        """Class probabilities for one row.

        Parameters
        ----------
        row : sequence
            Values in attribute order.

        Returns
        -------
        dict
            Class -> probability (sums to 1).
        """
        self._check()
        probs = dict.fromkeys(self.classes_, 0.0)
        self._probs(self.tree_, row, 1.0, probs)
        return probs

    def _probs(self, node: Node, row, weight: float, out: dict) -> None:
        if node.attribute is None:
            for c, v in node.dist.items():
                out[c] += weight * v / node.n
            return
        child = self._branch(node, row)
        if child is None:
            for ch in node.children.values():
                if ch.n > 0:
                    self._probs(ch, row, weight * ch.n / node.n, out)
        elif child.attribute is None and not child.n > 0:
            for c, v in node.dist.items():
                out[c] += weight * v / node.n
        else:
            self._probs(child, row, weight, out)

    def _branch(self, node: Node, row) -> Node | None:
        v = row[self._att_index[node.attribute]]
        if _is_missing(v):
            return None
        if node.kind == "numeric":
            return node.children["<=" if float(v) - node.threshold < _SMALL else ">"]
        return node.children.get(str(v))

    def _decide(self, probs: Mapping[str, float]) -> str:
        best, label = -1.0, self.classes_[0]
        for c in self.classes_:
            if _gr(probs[c], best):
                best, label = probs[c], c
        return label

    def predict_one(self, row: Sequence[Any]) -> str:
        """Most probable class of one row (ties: first class in ``classes_``)."""
        return self._decide(self.predict_proba_one(row))

    def predict(self, rows: Iterable[Sequence[Any]]) -> list:
        """Predicted class of each row."""
        return [self.predict_one(r) for r in rows]

    def compile(self) -> Callable[[Sequence[Any]], str]:
        """Generate a fast per-row predictor from Python source.

        Returns
        -------
        callable
            ``f(row) -> str``.  Known values are tested by nested
            ``if``/``else``; when a tested value is missing (or a nominal value
            is unknown) the call falls back to :meth:`predict_one`, so the
            result always equals ``predict_one(row)``.  The source is kept in
            ``f.__source__``.
        """
        self._check()
        lines = ["def _c45_predict(row):"]
        counter = [0]

        def leaf_label(node: Node, parent: Node | None) -> str:
            # an empty leaf predicts from its parent's distribution, like predict_one
            src = node if (node.n > 0 or parent is None) else parent
            return self._decide({c: v / src.n for c, v in src.dist.items()})

        def emit(node: Node, parent: Node | None, depth: int) -> None:
            pad = "    " * depth
            if node.attribute is None:
                lines.append(f"{pad}return {leaf_label(node, parent)!r}")
                return
            var = f"v{counter[0]}"
            counter[0] += 1
            lines.append(f"{pad}{var} = row[{self._att_index[node.attribute]}]")
            if node.kind == "numeric":
                lines.append(f"{pad}if {var} is None or {var} != {var} or {var}.__class__ is str:")
                lines.append(f"{pad}    return _fallback(row)")
                lines.append(f"{pad}if {var} - {node.threshold!r} < {_SMALL!r}:")
                emit(node.children["<="], node, depth + 1)
                lines.append(f"{pad}else:")
                emit(node.children[">"], node, depth + 1)
                return
            first = True
            for value, child in node.children.items():
                lines.append(f"{pad}{'if' if first else 'elif'} {var} == {value!r}:")
                emit(child, node, depth + 1)
                first = False
            lines.append(f"{pad}return _fallback(row)")

        emit(self.tree_, None, 1)
        source = "\n".join(lines) + "\n"
        namespace: dict = {"_fallback": self.predict_one}
        exec(compile(source, "<c45-tree>", "exec"), namespace)
        fn = namespace["_c45_predict"]
        fn.__source__ = source
        return fn

    # -- inspection ----------------------------------------------------
    def to_text(self) -> str:
        """The tree printed exactly like the body of Weka J48's output."""
        self._check()
        root = self.tree_
        lines: list[str] = []

        def leaf(node: Node) -> str:
            text = f"{node.label} ({_java_double(_round2(node.n))}"
            if _gr(node.errors, 0.0):
                text += f"/{_java_double(_round2(node.errors))}"
            return text + ")"

        def dump(node: Node, depth: int) -> None:
            for key, child in node.children.items():
                if node.kind == "numeric":
                    test = f"{node.attribute} {key} {_weka_num(node.threshold)}"
                else:
                    test = f"{node.attribute} = {key}"
                line = "|   " * depth + test
                if child.attribute is None:
                    lines.append(f"{line}: {leaf(child)}")
                else:
                    lines.append(line)
                    dump(child, depth + 1)

        if root.attribute is None:
            lines.append(f": {leaf(root)}")
        else:
            dump(root, 0)
        n_leaves, size = self._count(root)
        return "\n".join(lines) + f"\n\nNumber of Leaves  : \t{n_leaves}\n\nSize of the tree : \t{size}"

    @staticmethod
    def _count(node: Node) -> tuple:
        if node.attribute is None:
            return 1, 1
        leaves, size = 0, 1
        for child in node.children.values():
            l, s = C45._count(child)
            leaves, size = leaves + l, size + s
        return leaves, size

    def to_dot(self) -> str:
        """Graphviz DOT source of the tree (in the style of J48 ``-g``)."""
        self._check()

        def q(s: str) -> str:
            return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'

        out = ["digraph J48Tree {"]
        counter = [0]

        def walk(node: Node) -> int:
            me = counter[0]
            counter[0] += 1
            if node.attribute is None:
                text = f"{node.label} ({_java_double(_round2(node.n))}"
                if _gr(node.errors, 0.0):
                    text += f"/{_java_double(_round2(node.errors))}"
                out.append(f"N{me} [label={q(text + ')')} shape=box style=filled ]")
                return me
            out.append(f"N{me} [label={q(node.attribute)} ]")
            for key, child in node.children.items():
                edge = f"{key} {_weka_num(node.threshold)}" if node.kind == "numeric" else f"= {key}"
                child_id = counter[0]
                out.append(f"N{me}->N{child_id} [label={q(edge)}]")
                walk(child)
            return me

        walk(self.tree_)
        out.append("}")
        return "\n".join(out) + "\n"

    def paths(self) -> list:
        """Every root-to-leaf path as a :class:`Path` (empty leaves included)."""
        self._check()
        result: list[Path] = []

        def walk(node: Node, conds: tuple) -> None:
            if node.attribute is None:
                result.append(Path(conds, node.label, node.n, node.errors))
                return
            for key, child in node.children.items():
                if node.kind == "numeric":
                    cond = (node.attribute, key, node.threshold)
                else:
                    cond = (node.attribute, "==", key)
                walk(child, conds + (cond,))

        walk(self.tree_, ())
        return result

    # -- persistence ---------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-safe description of the fitted model (see :meth:`from_dict`)."""
        self._check()

        def node_dict(node: Node) -> dict:
            d = {"label": node.label, "n": node.n, "errors": node.errors,
                 "dist": [[c, v] for c, v in node.dist.items()]}
            if node.attribute is not None:
                d.update(attribute=node.attribute, kind=node.kind, threshold=node.threshold,
                         children=[[k, node_dict(c)] for k, c in node.children.items()])
            return d

        return {
            "format": "vrdemo.c45/1",
            "params": {"confidence": self.confidence, "min_leaf": self.min_leaf,
                       "prune": self.prune, "subtree_raising": self.subtree_raising,
                       "collapse": self.collapse},
            "classes": list(self.classes_),
            "attributes": [{"name": a.name, "kind": a.kind, "values": list(a.values)}
                           for a in self.attributes_],
            "tree": node_dict(self.tree_),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "C45":
        """Rebuild a fitted model from :meth:`to_dict` output."""
        if d.get("format") != "vrdemo.c45/1":
            raise ValueError(f"not a vrdemo C45 model: format {d.get('format')!r}")

        def node_of(nd: Mapping[str, Any]) -> Node:
            children = {}
            if nd.get("attribute") is not None:
                children = {k: node_of(c) for k, c in nd["children"]}
            thr = nd.get("threshold")
            return Node(nd.get("attribute"), nd.get("kind"), None if thr is None else float(thr),
                        children, nd["label"], float(nd["n"]), float(nd["errors"]),
                        {c: float(v) for c, v in nd["dist"]})

        model = cls(**d["params"])
        model.classes_ = list(d["classes"])
        model.attributes_ = [Attribute(a["name"], a["kind"], tuple(a["values"])) for a in d["attributes"]]
        model.tree_ = node_of(d["tree"])
        return model

    @property
    def _att_index(self) -> dict:
        cache = self.__dict__.get("_att_index_cache")
        if cache is None or cache[0] is not self.attributes_:
            cache = (self.attributes_, {a.name: i for i, a in enumerate(self.attributes_)})
            self.__dict__["_att_index_cache"] = cache
        return cache[1]
