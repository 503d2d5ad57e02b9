"""Per-frame attributes and segments as RDF facts, in the ontology's terms.

One recording becomes, under ``DATA[rec_id + "/..."]``:

* the recording (``vr:Recording``), its hands (``vr:Hand``) and objects
  (``vr:PhysicalObject``, with ``vr:objectType`` and ``vr:hasConnector``);
* one ``vr:Frame`` per frame (``<rec>/frame/<i>``) with ``vr:index``,
  ``vr:time``, ``vr:line``, ``vr:handFrame`` and, when both hands hold
  objects of different assemblies, the two-hand attributes ``vr:moving``,
  ``vr:objectDistance``, ``vr:collideFlag``, ``vr:connectFlag`` and
  ``vr:distance``, with ``vr:collideFlagSource`` and ``vr:connectFlagSource``
  (``vr:Given`` or ``vr:Derived``); it is typed (``rdf:type``) with the
  both-hands activity class its attributes define;
* one ``vr:HandFrame`` per hand per frame (``<rec>/frame/<i>/<hand>``) with
  ``vr:ofFrame``, ``vr:hand``, ``vr:moving``, ``vr:objectInHand`` (and
  ``vr:holds``) with ``vr:objectInHandSource``, ``vr:objectActedOn`` (and
  ``vr:actsOn``), ``vr:handState``, ``vr:speed``, ``vr:angularSpeed``, and
  typed with the activity class its attributes define;
* where the stage after the trees gave a hand-frame another label
  (reasoner/onsets.py), ``vr:refinedBy`` that stage and ``vr:refinedActivity``
  the label it gave;
* one ``vr:Segment`` per segment (``<rec>/segment/<k>``), with
  ``vr:activity`` (the class, punned, for queries) and, as SOMA models it,
  typed ``SOMA:PhysicalAction`` with ``dul:executesTask`` a task individual
  (``<rec>/segment/<k>/task``) of the activity's SOMA task class, or, for
  a rest (Idle), typed ``vr:Resting`` (see :func:`~.naming.observed`).

Activities are the activity classes ``vr:<Name>``; a two-hand
activity whose name is also a one-hand one takes the ``TwoHand`` class
(``Idle`` on the "both" channel is ``vr:TwoHandIdle``).

The writer formats N-Triples and Turtle directly (no rdflib on the write
path): a 324,000-frame recording is about ten million triples. rdflib is used
only to read facts back (:func:`.facts_reader.read_facts`), for tests and small files.
"""
from __future__ import annotations

import math
import os
from functools import lru_cache
from typing import Iterable, Mapping
from urllib.parse import quote

from rdflib import RDF, RDFS, XSD

from ..atomic import atomic_write
from .namespace import BASE, DATA, DUL, SOMA, VR
from .naming import class_iri, observed
from ..records import Attributes, Header, Segment
from ..errors import VrdemoError

__all__ = ["Syntax", "PREFIXES", "subject_block", "write_facts", "activity_iri", "resource_iri", "FactsError",
           "nt_literal", "nt_double", "facts_format"]

_RDF_TYPE = f"<{RDF.type}>"
_XSD_DOUBLE = f"<{XSD.double}>"
_XSD_INTEGER = f"<{XSD.integer}>"
_SAFE = "-._~!$&'()*+,;=:@/"


class FactsError(VrdemoError, ValueError):
    """Inputs that cannot be written as facts (misaligned chunks, unknown format)."""


# --------------------------------------------------------------------------- terms

def resource_iri(rec_id: str, *parts: str) -> str:
    """IRI of a generated individual, each part percent-encoded.

    >>> resource_iri("demo", "object", "rod 1")
    'https://w3id.org/vrdemo/data/demo/object/rod%201'
    """
    return str(DATA) + "/".join(quote(str(p), safe=_SAFE.replace("/", "")) for p in (rec_id, *parts))


@lru_cache(maxsize=1024)
def activity_iri(name: str, channel: str = "left") -> str:
    """The activity class for an activity name on a channel (:func:`~.naming.class_iri`).

    On the "both" channel, a name that also names a one-hand activity takes
    the ``TwoHand`` class. Names the rules do not know (activities a user
    added) are minted in the ontology's namespace, as the generated
    definitions name them.

    >>> activity_iri("Idle", "both").rsplit("#")[1]
    'TwoHandIdle'
    >>> activity_iri("Take", "right").rsplit("#")[1]
    'Take'
    """
    return str(class_iri("both" if channel == "both" else "hand", name))


def _escape(s: str) -> str:
    return (s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
            .replace("\r", "\\r").replace("\t", "\\t"))


def nt_literal(s: str) -> str:
    """A plain string literal in N-Triples / Turtle syntax.

    >>> nt_literal('a "b"\\n')
    '"a \\\\"b\\\\"\\\\n"'
    """
    return f'"{_escape(str(s))}"'


def _double_lex(x: float) -> str:
    if x != x:
        return "NaN"
    if x == math.inf:
        return "INF"
    if x == -math.inf:
        return "-INF"
    return repr(float(x))


def nt_double(x: float) -> str:
    """An ``xsd:double`` literal.

    >>> nt_double(1.5)
    '"1.5"^^<http://www.w3.org/2001/XMLSchema#double>'
    """
    return f'"{_double_lex(x)}"^^{_XSD_DOUBLE}'


def _nt_int(i: int) -> str:
    return f'"{int(i)}"^^{_XSD_INTEGER}'


# --------------------------------------------------------------------------- syntax

class Syntax:
    """How terms are spelt: N-Triples (full IRIs) or Turtle (prefixed names)."""

    def __init__(self, turtle: bool):
        self.turtle = turtle

    def vr(self, term) -> str:
        s = str(term)
        if self.turtle and s.startswith(BASE):
            local = s[len(BASE):]
            if local and all(c.isalnum() or c in "_-" for c in local) and not local[0].isdigit():
                return "vr:" + local
        return f"<{s}>"

    def iri(self, s: str) -> str:
        return f"<{s}>"

    def integer(self, i: int) -> str:
        return str(int(i)) if self.turtle else _nt_int(i)

    def double(self, x: float) -> str:
        return f'"{_double_lex(x)}"^^xsd:double' if self.turtle else nt_double(x)

    def string(self, s: str) -> str:
        return nt_literal(s)

    def boolean(self, b: bool) -> str:
        lex = "true" if b else "false"
        return lex if self.turtle else f'"{lex}"^^<{XSD.boolean}>'

    def rdf_type(self) -> str:
        return "a" if self.turtle else _RDF_TYPE


PREFIXES = (f"@prefix vr: <{BASE}> .\n@prefix data: <{DATA}> .\n"
            f"@prefix rdf: <{RDF}> .\n@prefix rdfs: <{RDFS}> .\n@prefix xsd: <{XSD}> .\n\n")


def subject_block(syn: Syntax, s: str, pairs: list[tuple[str, str]]) -> str:
    """All triples of one subject: ``;`` grouped in Turtle, one per line in N-Triples."""
    if syn.turtle:
        body = " ;\n    ".join(f"{p} {o}" for p, o in pairs)
        return f"{s} {body} .\n"
    return "".join(f"{s} {p} {o} .\n" for p, o in pairs)


# --------------------------------------------------------------------------- writer

def facts_format(path: str, fmt: str | None) -> str:
    """``"nt"`` or ``"ttl"``: ``fmt`` if given (any common spelling), else from the extension."""
    if fmt is None:
        ext = os.path.splitext(str(path))[1].lower()
        fmt = {".nt": "nt", ".ttl": "ttl"}.get(ext)
        if fmt is None:
            raise FactsError(f"{path}: cannot tell the RDF format from the extension (use .nt or .ttl)")
    known = {"ntriples": "nt", "nt": "nt", "n-triples": "nt", "turtle": "ttl", "ttl": "ttl"}.get(fmt.lower())
    if known is None:
        raise FactsError(f"unknown facts format {fmt!r} (use 'nt' or 'ttl')")
    return known


def write_facts(path, header: Header, attributes_iter: Iterable[Attributes],
                labels_iter: Iterable[Mapping[str, list]] | None,
                segments: Iterable[Segment] = (), rec_id: str = "demo",
                fmt: str | None = None) -> int:
    """Write a recording's attributes, labels and segments as RDF facts.

    Streams over the chunks: memory stays bounded by one chunk. The file is
    written to a temporary file in the same folder and renamed at the end, so
    a failure never leaves a partial file at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.nt`` (N-Triples) or ``.ttl`` (Turtle) unless ``fmt``.
    header : Header
        The recording's hands and objects.
    attributes_iter : iterable of Attributes
        Consecutive chunks of per-frame attributes, as the attribute stage
        made them: each value the recording gives is written as given, and
        ``vr:objectInHandSource``, ``vr:collideFlagSource`` and
        ``vr:connectFlagSource`` say which were given and which derived.
    labels_iter : iterable of dict or None
        One dict per chunk, channel ("left", "right", "both") -> list of an
        activity name or ``None`` per frame of the chunk; and optionally
        ``"defined"``: the same for the labels the definitions give the
        frames' attributes (the trees'). A frame is typed with the latter;
        where the two differ, ``vr:refinedBy`` names the stage that gave the
        frame its label and ``vr:refinedActivity`` the label, so a frame's
        type never contradicts its attributes. ``None``: no labels.
    segments : iterable of Segment
        Segments of the recording (``<rec>/segment/<k>`` in the given order).
    rec_id : str
        Names the recording's individuals, ``DATA[rec_id + "/..."]``.
    fmt : {"nt", "ttl"}, optional
        Overrides the extension.

    Returns
    -------
    int
        The number of triples written.

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> from vrdemo.reasoner.records import Header, ObjectSpec
    >>> h = Header(rate_hz=90.0, hands=("left", "right"), objects=(ObjectSpec("rod_1", "rod"),))
    >>> from vrdemo.reasoner.attributes import empty_attributes
    >>> a = empty_attributes(1, 2)
    >>> p = os.path.join(tempfile.mkdtemp(), "f.nt")
    >>> write_facts(p, h, [a], [{"left": ["Idle"], "right": ["Idle"], "both": [None]}])
    41
    """
    kind = facts_format(path, fmt)
    with atomic_write(path, "w", newline="\n", buffering=1 << 20) as out:
        n = _write(out, Syntax(kind == "ttl"), header, attributes_iter, labels_iter,
                   segments, rec_id)
    return n


def _write(out, syn: Syntax, header: Header, attributes_iter, labels_iter, segments, rec_id) -> int:
    if syn.turtle:
        out.write(PREFIXES)
    ids = _Individuals(syn, header, rec_id)
    count = _write_recording(out, syn, header, ids)
    count += _write_frames(out, _FrameTerms(syn, header, ids), attributes_iter, labels_iter)
    count += _write_segments(out, syn, header, ids, segments)
    return count


class _Individuals:
    """The IRIs of one recording's individuals: the recording, its hands and objects."""

    def __init__(self, syn: Syntax, header: Header, rec_id: str):
        self.rec_id = rec_id
        self.rec = syn.iri(resource_iri(rec_id))
        self.hands = list(header.hands)
        self.hand = [syn.iri(resource_iri(rec_id, "hand", h)) for h in self.hands]
        self.obj = [syn.iri(resource_iri(rec_id, "object", o.id)) for o in header.objects]
        self.frame_base = resource_iri(rec_id, "frame") + "/"
        self._obj_by_id = {o.id: oi for o, oi in zip(header.objects, self.obj)}
        self._syn = syn

    def obj_ref(self, oid: str) -> str:
        """An object's IRI by its id (one not in the header gets one of its own)."""
        r = self._obj_by_id.get(oid)
        return r if r is not None else self._syn.iri(resource_iri(self.rec_id, "object", oid))


def _write_recording(out, syn: Syntax, header: Header, ids: _Individuals) -> int:
    """The recording, its hands, its objects and their connectors; returns the triples written."""
    a = syn.rdf_type()
    p_in_rec = syn.vr(VR.inRecording)
    head = [(a, syn.vr(VR.Recording)), (syn.vr(RDFS.label), syn.string(ids.rec_id))]
    if header.task:
        head.append((syn.vr(VR.label), syn.string(header.task)))
    blocks = [(ids.rec, head)]
    for h, hi in zip(ids.hands, ids.hand):
        blocks.append((hi, [(a, syn.vr(VR.Hand)), (syn.vr(RDFS.label), syn.string(h)), (p_in_rec, ids.rec)]))
    for o, oi in zip(header.objects, ids.obj):
        conns = [syn.iri(resource_iri(ids.rec_id, "connector", f"{o.id}.{c.id}")) for c in o.connectors]
        blocks.append((oi, [(a, syn.vr(VR.PhysicalObject)), (syn.vr(RDFS.label), syn.string(o.id)),
                            (syn.vr(VR.objectType), syn.string(o.type)), (p_in_rec, ids.rec)]
                       + [(syn.vr(VR.hasConnector), ci) for ci in conns]))
        for c, ci in zip(o.connectors, conns):
            blocks.append((ci, [(a, syn.vr(VR.Connector)), (syn.vr(RDFS.label), syn.string(f"{o.id}.{c.id}"))]))
    for subject, pairs in blocks:
        out.write(subject_block(syn, subject, pairs))
    return sum(len(pairs) for _, pairs in blocks)


class _Terms:
    """Literals and activity classes in one syntax, each activity spelt once."""

    def __init__(self, syn: Syntax):
        self.syn, self.turtle = syn, syn.turtle
        self.a = syn.rdf_type()
        self._act: dict = {}
        if self.turtle:
            self.dbl = lambda x: f'"{_lex(x)}"^^xsd:double'
            self.integer = str
        else:
            self.dbl = lambda x: f'"{_lex(x)}"^^{_XSD_DOUBLE}'
            self.integer = lambda i: f'"{i}"^^{_XSD_INTEGER}'

    def act(self, name: str, channel: str) -> str:
        """The activity class of ``name`` on ``channel``."""
        v = self._act.get((name, channel))
        if v is None:
            v = self._act[(name, channel)] = self.syn.vr(activity_iri(name, channel))
        return v


class _FrameTerms(_Terms):
    """Everything a frame's triples spell that does not change from frame to frame, spelt once."""

    def __init__(self, syn: Syntax, header: Header, ids: _Individuals):
        super().__init__(syn)
        self.ids = ids
        a = self.a
        P = self.P = {name: syn.vr(VR[name]) for name in (
            "index", "time", "line", "handFrame", "ofFrame", "hand", "moving", "objectInHand",
            "holds", "objectActedOn", "actsOn", "handState", "speed", "angularSpeed", "activity",
            "objectDistance", "collideFlag", "connectFlag", "distance", "objectInHandSource",
            "collideFlagSource", "connectFlagSource", "refinedBy", "refinedActivity")}
        MOVE = (syn.vr(VR.Moving_NotMove), syn.vr(VR.Moving_Move))
        STATE = (syn.vr(VR.HandState_Open), syn.vr(VR.HandState_Close))
        DIST = (syn.vr(VR.ObjectDistance_far), syn.vr(VR.ObjectDistance_close))
        COLL = (syn.vr(VR.CollideFlag_False), syn.vr(VR.CollideFlag_True))
        CONN = (syn.vr(VR.ConnectFlag_False), syn.vr(VR.ConnectFlag_True))
        SOURCE = (syn.vr(VR.Derived), syn.vr(VR.Given))
        IN_NULL, IN_SOME = syn.vr(VR.ObjectInHand_Null), syn.vr(VR.ObjectInHand_Something)
        ON_NULL, ON_SOME = syn.vr(VR.ObjectActedOn_Null), syn.vr(VR.ObjectActedOn_Something)

        def po(p, o):
            return f"{P[p]} {o}"
        self.TYPE_F, self.TYPE_HF = f"{a} {syn.vr(VR.Frame)}", f"{a} {syn.vr(VR.HandFrame)}"
        self.IN_REC = f"{syn.vr(VR.inRecording)} {ids.rec}"
        self.HAND_PO = [po("hand", hi) for hi in ids.hand]
        self.MOVE_PO = [po("moving", m) for m in MOVE]
        self.STATE_PO = [po("handState", x) for x in STATE]
        self.BOTH_PO = {(m, c, k, n): [po("moving", MOVE[m]), po("objectDistance", DIST[c]),
                                       po("collideFlag", COLL[k]), po("connectFlag", CONN[n])]
                        for m in (0, 1) for c in (0, 1) for k in (0, 1) for n in (0, 1)}
        self.BOTH_SOURCE_PO = {(k, n): [po("collideFlagSource", SOURCE[k]), po("connectFlagSource", SOURCE[n])]
                               for k in (0, 1) for n in (0, 1)}
        self.HELD_SOURCE_PO = [po("objectInHandSource", x) for x in SOURCE]
        self.INHAND_PO = ([[po("objectInHand", IN_SOME), po("holds", oi)] for oi in ids.obj]
                          + [[po("objectInHand", IN_NULL)]])
        self.ACTON_PO = ([[po("objectActedOn", ON_SOME), po("actsOn", oi)] for oi in ids.obj]
                         + [[po("objectActedOn", ON_NULL)]])
        self.PI, self.PT, self.PL, self.PHF, self.POF = (P[x] + " " for x in ("index", "time", "line", "handFrame",
                                                                               "ofFrame"))
        self.PSP, self.PAN, self.PD = P["speed"] + " ", P["angularSpeed"] + " ", P["distance"] + " "
        self.REFINED = po("refinedBy", syn.vr(VR.OnsetStage))
        self._typed: dict = {}
        self._refined: dict = {}

    def typed(self, name: str, channel: str) -> str:
        """``a <class>``: a frame typed with the activity its attributes define."""
        v = self._typed.get((name, channel))
        if v is None:
            v = self._typed[(name, channel)] = f"{self.a} {self.act(name, channel)}"
        return v

    def refined(self, name: str | None, channel: str) -> list[str]:
        """The triples of a label a later stage gave a frame (which stage, and the activity)."""
        key = (name, channel)
        v = self._refined.get(key)
        if v is None:
            v = [self.REFINED]
            if name is not None:
                v.append(f"{self.P['refinedActivity']} {self.act(name, channel)}")
            self._refined[key] = v
        return v

    def subject(self, s: str, pos: list[str]) -> str:
        """One subject's triples, as Turtle (``;``) or N-Triples lines."""
        return s + " " + (" ;\n    " if self.turtle else f" .\n{s} ").join(pos) + " .\n"


def _chunk_labels(labels, n: int, i0: int) -> tuple[dict, dict]:
    """A chunk's final labels and the definitions' labels, per channel, checked against its length."""
    if not labels:
        return {}, {}
    out = {}
    for ch, seq in labels.items():
        if ch == "defined":
            continue
        if len(seq) != n:
            raise FactsError(f"labels for {ch!r} have {len(seq)} entries, chunk has {n} frames (frame {i0})")
        out[ch] = seq
    defined = labels.get("defined") or out
    return out, defined


def _label_pos(T: _FrameTerms, final, defined, channel: str) -> list[str]:
    """A frame's label triples on one channel: typed with the activity its attributes define, and
    the label a later stage gave it when that differs."""
    pos = [T.typed(defined, channel)] if defined is not None else []
    if final != defined:
        pos += T.refined(final, channel)
    return pos


def _write_frames(out, T: _FrameTerms, attributes_iter, labels_iter) -> int:
    """One ``vr:Frame`` and one ``vr:HandFrame`` per hand per frame; returns the triples written."""
    count = 0
    hands = T.ids.hands
    hand_q = [quote(h, safe="-._~") for h in hands]
    label_chunks = iter(labels_iter) if labels_iter is not None else None
    dbl, integer = T.dbl, T.integer
    i0 = 0
    for chunk in attributes_iter:
        n = len(chunk)
        labels = next(label_chunks, None) if label_chunks is not None else None
        if label_chunks is not None and labels is None:
            raise FactsError(f"labels end before the attributes (frame {i0})")
        lab, defined = _chunk_labels(labels, n, i0)
        both_lab, both_def = lab.get("both"), defined.get("both")
        t = chunk.t.tolist(); line = chunk.line.tolist()
        bv = chunk.both_valid.tolist(); bm = chunk.both_moving.tolist()
        cl = chunk.close.tolist(); co = chunk.collide.tolist(); cn = chunk.connect.tolist()
        cg, ng, hg = chunk.collide_given.tolist(), chunk.connect_given.tolist(), chunk.held_given.tolist()
        dist = chunk.distance.tolist()
        per_hand = [(chunk.moving[:, k].tolist(), chunk.in_hand[:, k].tolist(), chunk.acted_on[:, k].tolist(),
                     chunk.closed[:, k].tolist(), chunk.speed[:, k].tolist(), chunk.angular[:, k].tolist(),
                     lab.get(hands[k]), defined.get(hands[k])) for k in range(len(hands))]
        parts = []
        push = parts.append
        for j in range(n):
            i = i0 + j
            fs = f"<{T.ids.frame_base}{i}>"
            hfs = [f"<{T.ids.frame_base}{i}/{hq}>" for hq in hand_q]
            pos = [T.TYPE_F, T.IN_REC, T.PI + integer(i), T.PT + dbl(t[j]), T.PL + integer(line[j])]
            pos += [T.PHF + hf for hf in hfs]
            if bv[j]:
                pos += T.BOTH_PO[(bm[j], cl[j], co[j], cn[j])]
                pos += T.BOTH_SOURCE_PO[(cg[j], ng[j])]
                d = dist[j]
                if d == d:
                    pos.append(T.PD + dbl(d))
            if both_lab is not None:
                pos += _label_pos(T, both_lab[j], both_def[j], "both")
            push(T.subject(fs, pos))
            count += len(pos)
            ofs = T.POF + fs
            held_source = T.HELD_SOURCE_PO[hg[j]]
            for k, hf in enumerate(hfs):
                mv, ih, ao, clo, sp, an, hl, hd = per_hand[k]
                pos = [T.TYPE_HF, ofs, T.HAND_PO[k], T.MOVE_PO[mv[j]], T.STATE_PO[clo[j]],
                       T.PSP + dbl(sp[j]), T.PAN + dbl(an[j]), held_source]
                pos += T.INHAND_PO[ih[j]]      # -1 picks the Null entry
                pos += T.ACTON_PO[ao[j]]
                if hl is not None:
                    pos += _label_pos(T, hl[j], hd[j], hands[k])
                push(T.subject(hf, pos))
                count += len(pos)
        out.write("".join(parts))
        i0 += n
    if label_chunks is not None and next(label_chunks, None) is not None:
        raise FactsError(f"more label chunks than attribute chunks ({i0} frames)")
    return count


def _write_segments(out, syn: Syntax, header: Header, ids: _Individuals, segments) -> int:
    """One ``vr:Segment`` per segment, an action executing a task individual of its SOMA task class
    (a rest typed with its state class); returns the triples written."""
    count = 0
    terms = _Terms(syn)
    a, dbl, integer = terms.a, terms.dbl, terms.integer
    P = {name: syn.vr(VR[name]) for name in ("activity", "hand", "holds", "actsOn")}
    for k, seg in enumerate(segments):
        s = syn.iri(resource_iri(ids.rec_id, "segment", str(k)))
        kind, cls = observed("both" if seg.channel == "both" else "hand", seg.activity)
        pairs = [(a, syn.vr(VR.Segment))]
        if kind == "action":
            task = syn.iri(resource_iri(ids.rec_id, "segment", str(k), "task"))
            pairs += [(a, syn.iri(SOMA.PhysicalAction)), (syn.iri(DUL.executesTask), task)]
            out.write(subject_block(syn, task, [(a, syn.iri(cls))]))
            count += 1
        else:
            pairs.append((a, syn.vr(cls)))
        pairs += [(syn.vr(VR.inRecording), ids.rec), (syn.vr(VR.channel), syn.string(seg.channel)),
                  (P["activity"], terms.act(seg.activity, seg.channel)),
                  (syn.vr(VR.label), syn.string(seg.activity)),
                  (syn.vr(VR.startTime), dbl(seg.t_start)), (syn.vr(VR.endTime), dbl(seg.t_end)),
                  (syn.vr(VR.startFrame), integer(seg.start)), (syn.vr(VR.endFrame), integer(seg.end)),
                  (syn.vr(VR.duration), dbl(seg.t_end - seg.t_start))]
        if seg.channel in ids.hands:
            pairs.append((P["hand"], ids.hand[ids.hands.index(seg.channel)]))
        elif seg.channel == "both":
            pairs += [(P["hand"], hi) for hi in ids.hand]
        involved = []
        if seg.object_in_hand:
            pairs.append((P["holds"], ids.obj_ref(seg.object_in_hand)))
            involved.append(seg.object_in_hand)
        if seg.object_acted_on:
            pairs.append((P["actsOn"], ids.obj_ref(seg.object_acted_on)))
            involved.append(seg.object_acted_on)
        involved += [o for o in seg.objects if o]
        for oid in dict.fromkeys(involved):
            pairs.append((syn.vr(VR.involves), ids.obj_ref(oid)))
        out.write(subject_block(syn, s, pairs))
        count += len(pairs)
    return count


def _lex(x: float) -> str:
    r = repr(x)
    return {"nan": "NaN", "inf": "INF", "-inf": "-INF"}.get(r, r)
