"""Per-frame attributes and segments as RDF facts, in the ontology's terms.

One recording becomes, under ``DATA[rec_id + "/..."]``:

* the recording (``vr:Recording``), its hands (``vr:Hand``) and objects
  (``vr:PhysicalObject``, with ``vr:objectType`` and ``vr:hasConnector``);
* one ``vr:Frame`` per frame (``<rec>/frame/<i>``) with ``vr:index``,
  ``vr:time``, ``vr:line``, ``vr:handFrame`` and, when both hands hold
  objects of different assemblies, the two-hand attributes ``vr:moving``,
  ``vr:objectDistance``, ``vr:collideFlag``, ``vr:connectFlag`` and
  ``vr:distance``; it is typed (``rdf:type``) with its both-hands activity class;
* one ``vr:HandFrame`` per hand per frame (``<rec>/frame/<i>/<hand>``) with
  ``vr:ofFrame``, ``vr:hand``, ``vr:moving``, ``vr:objectInHand`` (and
  ``vr:holds``), ``vr:objectActedOn`` (and ``vr:actsOn``), ``vr:handState``,
  ``vr:speed``, ``vr:angularSpeed``, and typed with its activity class;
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
        Consecutive chunks of per-frame attributes, the ones the labels were
        given for: the pipeline passes them as the onset stage rewrote them
        (:mod:`~vrdemo.reasoner.onsets`), so that every labelled hand-frame's
        attributes agree with its class.
    labels_iter : iterable of dict or None
        One dict per chunk, channel ("left", "right", "both") -> list of an
        activity name or ``None`` per frame of the chunk. ``None``: no labels.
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
    >>> a = Attributes(line=np.array([2]), t=np.array([0.0]), moving=np.zeros((1, 2), bool),
    ...     in_hand=np.full((1, 2), -1, np.int32), acted_on=np.full((1, 2), -1, np.int32),
    ...     closed=np.zeros((1, 2), bool), speed=np.zeros((1, 2)), angular=np.zeros((1, 2)),
    ...     both_valid=np.zeros(1, bool), both_moving=np.zeros(1, bool), close=np.zeros(1, bool),
    ...     collide=np.zeros(1, bool), connect=np.zeros(1, bool), distance=np.full(1, np.nan))
    >>> p = os.path.join(tempfile.mkdtemp(), "f.nt")
    >>> write_facts(p, h, [a], [{"left": ["Idle"], "right": ["Idle"], "both": [None]}])
    39
    """
    kind = facts_format(path, fmt)
    with atomic_write(path, "w", newline="\n", buffering=1 << 20) as out:
        n = _write(out, Syntax(kind == "ttl"), header, attributes_iter, labels_iter,
                   segments, rec_id)
    return n


def _write(out, syn: Syntax, header: Header, attributes_iter, labels_iter, segments, rec_id) -> int:
    count = 0
    if syn.turtle:
        out.write(PREFIXES)
    a = syn.rdf_type()
    rec = syn.iri(resource_iri(rec_id))
    p_in_rec = syn.vr(VR.inRecording)
    # ---- recording, hands, objects, connectors
    head = [(a, syn.vr(VR.Recording)), (syn.vr(RDFS.label), syn.string(rec_id))]
    if header.task:
        head.append((syn.vr(VR.label), syn.string(header.task)))
    out.write(subject_block(syn, rec, head))
    count += len(head)
    hands = list(header.hands)
    hand_iri = [syn.iri(resource_iri(rec_id, "hand", h)) for h in hands]
    for h, hi in zip(hands, hand_iri):
        pairs = [(a, syn.vr(VR.Hand)), (syn.vr(RDFS.label), syn.string(h)), (p_in_rec, rec)]
        out.write(subject_block(syn, hi, pairs))
        count += len(pairs)
    obj_iri = [syn.iri(resource_iri(rec_id, "object", o.id)) for o in header.objects]
    for o, oi in zip(header.objects, obj_iri):
        pairs = [(a, syn.vr(VR.PhysicalObject)), (syn.vr(RDFS.label), syn.string(o.id)),
                 (syn.vr(VR.objectType), syn.string(o.type)), (p_in_rec, rec)]
        conns = [syn.iri(resource_iri(rec_id, "connector", f"{o.id}.{c.id}")) for c in o.connectors]
        pairs += [(syn.vr(VR.hasConnector), ci) for ci in conns]
        out.write(subject_block(syn, oi, pairs))
        count += len(pairs)
        for c, ci in zip(o.connectors, conns):
            cp = [(a, syn.vr(VR.Connector)), (syn.vr(RDFS.label), syn.string(f"{o.id}.{c.id}"))]
            out.write(subject_block(syn, ci, cp))
            count += len(cp)

    # ---- per frame: everything that does not change is spelt once here
    P = {name: syn.vr(VR[name]) for name in (
        "index", "time", "line", "handFrame", "ofFrame", "hand", "moving", "objectInHand",
        "holds", "objectActedOn", "actsOn", "handState", "speed", "angularSpeed", "activity",
        "objectDistance", "collideFlag", "connectFlag", "distance")}
    MOVE = (syn.vr(VR.Moving_NotMove), syn.vr(VR.Moving_Move))
    STATE = (syn.vr(VR.HandState_Open), syn.vr(VR.HandState_Close))
    DIST = (syn.vr(VR.ObjectDistance_far), syn.vr(VR.ObjectDistance_close))
    COLL = (syn.vr(VR.CollideFlag_False), syn.vr(VR.CollideFlag_True))
    CONN = (syn.vr(VR.ConnectFlag_False), syn.vr(VR.ConnectFlag_True))
    IN_NULL, IN_SOME = syn.vr(VR.ObjectInHand_Null), syn.vr(VR.ObjectInHand_Something)
    ON_NULL, ON_SOME = syn.vr(VR.ObjectActedOn_Null), syn.vr(VR.ObjectActedOn_Something)
    T_FRAME, T_HF = syn.vr(VR.Frame), syn.vr(VR.HandFrame)
    frame_base = resource_iri(rec_id, "frame") + "/"
    hand_q = [quote(h, safe="-._~") for h in hands]
    act_cache: dict[tuple[str, str], str] = {}

    def act(name, channel):
        key = (name, channel)
        v = act_cache.get(key)
        if v is None:
            v = act_cache[key] = syn.vr(activity_iri(name, channel))
        return v

    turtle = syn.turtle
    special = {"nan": "NaN", "inf": "INF", "-inf": "-INF"}

    def po(p, o):
        return f"{P[p]} {o}"

    # predicate-object pairs spelt once; a subject's triples are joined per subject
    TYPE_F, TYPE_HF = f"{a} {T_FRAME}", f"{a} {T_HF}"
    IN_REC = f"{p_in_rec} {rec}"
    HAND_PO = [po("hand", hi) for hi in hand_iri]
    MOVE_PO = [po("moving", m) for m in MOVE]
    STATE_PO = [po("handState", x) for x in STATE]
    BOTH_PO = {(m, c, k, n): [po("moving", MOVE[m]), po("objectDistance", DIST[c]),
                              po("collideFlag", COLL[k]), po("connectFlag", CONN[n])]
               for m in (0, 1) for c in (0, 1) for k in (0, 1) for n in (0, 1)}
    INHAND_PO = [[po("objectInHand", IN_SOME), po("holds", oi)] for oi in obj_iri] + [[po("objectInHand", IN_NULL)]]
    ACTON_PO = [[po("objectActedOn", ON_SOME), po("actsOn", oi)] for oi in obj_iri] + [[po("objectActedOn", ON_NULL)]]
    PI, PT, PL, PHF, POF = (P[x] + " " for x in ("index", "time", "line", "handFrame", "ofFrame"))
    PSP, PAN, PD = P["speed"] + " ", P["angularSpeed"] + " ", P["distance"] + " "
    act_po_cache: dict = {}

    def act_po(name, channel):
        v = act_po_cache.get((name, channel))
        if v is None:
            v = act_po_cache[(name, channel)] = f"{a} {act(name, channel)}"
        return v

    def lex(x):
        r = repr(x)
        return special.get(r, r)

    if turtle:
        def dbl(x):
            return f'"{lex(x)}"^^xsd:double'
        integer = str
    else:
        def dbl(x):
            return f'"{lex(x)}"^^{_XSD_DOUBLE}'
        def integer(i):
            return f'"{i}"^^{_XSD_INTEGER}'

    label_chunks = iter(labels_iter) if labels_iter is not None else None
    i0 = 0
    for chunk in attributes_iter:
        n = len(chunk)
        mov = chunk.moving
        labels = next(label_chunks, None) if label_chunks is not None else None
        if label_chunks is not None and labels is None:
            raise FactsError(f"labels end before the attributes (frame {i0})")
        lab = {}
        if labels:
            for ch, seq in labels.items():
                if len(seq) != n:
                    raise FactsError(f"labels for {ch!r} have {len(seq)} entries, chunk has {n} frames "
                                     f"(frame {i0})")
                lab[ch] = seq
        both_lab = lab.get("both")
        t = chunk.t.tolist(); line = chunk.line.tolist()
        bv = chunk.both_valid.tolist(); bm = chunk.both_moving.tolist()
        cl = chunk.close.tolist(); co = chunk.collide.tolist(); cn = chunk.connect.tolist()
        dist = chunk.distance.tolist()
        per_hand = []
        for k in range(len(hands)):
            per_hand.append((
                mov[:, k].tolist(), chunk.in_hand[:, k].tolist(),
                chunk.acted_on[:, k].tolist(), chunk.closed[:, k].tolist(),
                chunk.speed[:, k].tolist(), chunk.angular[:, k].tolist(),
                lab.get(hands[k])))
        parts = []
        push = parts.append
        for j in range(n):
            i = i0 + j
            fs = f"<{frame_base}{i}>"
            hfs = [f"<{frame_base}{i}/{hq}>" for hq in hand_q]
            pos = [TYPE_F, IN_REC, PI + integer(i), PT + dbl(t[j]), PL + integer(line[j])]
            pos += [PHF + hf for hf in hfs]
            if bv[j]:
                pos += BOTH_PO[(bm[j], cl[j], co[j], cn[j])]
                d = dist[j]
                if d == d:
                    pos.append(PD + dbl(d))
            if both_lab is not None and both_lab[j] is not None:
                pos.append(act_po(both_lab[j], "both"))
            push(fs + " " + (" ;\n    " if turtle else f" .\n{fs} ").join(pos) + " .\n")
            count += len(pos)
            ofs = POF + fs
            for k, hf in enumerate(hfs):
                mv, ih, ao, clo, sp, an, hl = per_hand[k]
                pos = [TYPE_HF, ofs, HAND_PO[k], MOVE_PO[mv[j]], STATE_PO[clo[j]],
                       PSP + dbl(sp[j]), PAN + dbl(an[j])]
                pos += INHAND_PO[ih[j]]      # -1 picks the Null entry
                pos += ACTON_PO[ao[j]]
                if hl is not None and hl[j] is not None:
                    pos.append(act_po(hl[j], hands[k]))
                push(hf + " " + (" ;\n    " if turtle else f" .\n{hf} ").join(pos) + " .\n")
                count += len(pos)
        out.write("".join(parts))
        i0 += n
    if label_chunks is not None and next(label_chunks, None) is not None:
        raise FactsError(f"more label chunks than attribute chunks ({i0} frames)")

    # ---- segments: events; an action executes a task individual of its SOMA task class
    obj_by_id = {o.id: oi for o, oi in zip(header.objects, obj_iri)}

    def obj_ref(oid):
        r = obj_by_id.get(oid)
        return r if r is not None else syn.iri(resource_iri(rec_id, "object", oid))

    for k, seg in enumerate(segments):
        s = syn.iri(resource_iri(rec_id, "segment", str(k)))
        kind, cls = observed("both" if seg.channel == "both" else "hand", seg.activity)
        pairs = [(a, syn.vr(VR.Segment))]
        if kind == "action":
            task = syn.iri(resource_iri(rec_id, "segment", str(k), "task"))
            pairs += [(a, syn.iri(SOMA.PhysicalAction)), (syn.iri(DUL.executesTask), task)]
            out.write(subject_block(syn, task, [(a, syn.iri(cls))]))
            count += 1
        else:
            pairs.append((a, syn.vr(cls)))
        pairs += [(p_in_rec, rec), (syn.vr(VR.channel), syn.string(seg.channel)),
                 (P["activity"], act(seg.activity, seg.channel)),
                 (syn.vr(VR.label), syn.string(seg.activity)),
                 (syn.vr(VR.startTime), dbl(seg.t_start)), (syn.vr(VR.endTime), dbl(seg.t_end)),
                 (syn.vr(VR.startFrame), integer(seg.start)), (syn.vr(VR.endFrame), integer(seg.end)),
                 (syn.vr(VR.duration), dbl(seg.t_end - seg.t_start))]
        if seg.channel in hands:
            pairs.append((P["hand"], hand_iri[hands.index(seg.channel)]))
        elif seg.channel == "both":
            pairs += [(P["hand"], hi) for hi in hand_iri]
        involved = []
        if seg.object_in_hand:
            pairs.append((P["holds"], obj_ref(seg.object_in_hand)))
            involved.append(seg.object_in_hand)
        if seg.object_acted_on:
            pairs.append((P["actsOn"], obj_ref(seg.object_acted_on)))
            involved.append(seg.object_acted_on)
        involved += [o for o in seg.objects if o]
        for oid in dict.fromkeys(involved):
            pairs.append((syn.vr(VR.involves), obj_ref(oid)))
        out.write(subject_block(syn, s, pairs))
        count += len(pairs)
    return count
