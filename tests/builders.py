"""Small literal recordings and records shared by the tests."""
from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from vrdemo.reasoner.records import Chunk, Connector, Header, ObjectSpec

ROD = {"id": "rod_1", "type": "rod", "size": [0.02, 0.02, 0.30],
       "connectors": [{"id": "a", "pos": [0, 0, 0.15], "forward": [0, 0, 1], "up": [0, 1, 0]},
                      {"id": "b", "pos": [0, 0, -0.15], "forward": [0, 0, -1], "up": [0, 1, 0]}]}
NODE = {"id": "node_1", "type": "node", "size": [0.05, 0.05, 0.05],
        "connectors": [{"id": "c0", "pos": [0, 0, 0.025], "forward": [0, 0, -1], "up": [0, 1, 0]}]}


def header_dict(objects=(ROD, NODE), hands=("left", "right"), **extra):
    return {"format": "vr-demonstration", "version": 1, "rate_hz": 90, "hands": list(hands),
            "objects": [dict(o) for o in objects], **extra}


def header_record(objects=(ROD, NODE), hands=("left", "right")) -> Header:
    specs = []
    for o in objects:
        cs = tuple(Connector(c["id"], tuple(c["pos"]), tuple(c["forward"]), tuple(c["up"]))
                   for c in o.get("connectors", []))
        specs.append(ObjectSpec(o["id"], o["type"], tuple(o["size"]) if "size" in o else None, cs))
    return Header(90.0, tuple(hands), tuple(specs))


def write_lines(path, lines, gz=False):
    data = "".join((json.dumps(x) if not isinstance(x, str) else x) + "\n" for x in lines)
    if gz:
        with gzip.open(path, "wt", encoding="utf-8") as f:
            f.write(data)
    else:
        with open(path, "w", encoding="utf-8") as f:
            f.write(data)
    return path


def chunk_from_arrays(t, hand_pos, hand_quat, grip, obj_pos, obj_quat, held=None, contacts=None,
                      connectable=None, events=None, truth=None) -> Chunk:
    n = len(t)
    return Chunk(np.arange(n) + 2, np.asarray(t, float), np.asarray(hand_pos, float),
                 np.asarray(hand_quat, float), np.asarray(grip, np.int8), np.asarray(obj_pos, float),
                 np.asarray(obj_quat, float), held or [None] * n, contacts or [None] * n,
                 connectable or [None] * n, events or [[] for _ in range(n)], truth or [None] * n)


def split_chunk(c: Chunk, size: int) -> list[Chunk]:
    out = []
    for s in range(0, len(c), size):
        e = s + size
        out.append(Chunk(c.line[s:e], c.t[s:e], c.hand_pos[s:e], c.hand_quat[s:e], c.grip[s:e],
                         c.obj_pos[s:e], c.obj_quat[s:e], c.held[s:e], c.contacts[s:e],
                         c.connectable[s:e], c.events[s:e], c.truth[s:e]))
    return out


def yaw_quat(angle):
    return [0.0, 0.0, float(np.sin(angle / 2)), float(np.cos(angle / 2))]


def have_java() -> bool:
    """Whether the OWL reasoners can start (a Java runtime is found); the ``java`` tests skip without."""
    from vrdemo.reasoner.knowledge import owl
    try:
        owl.java_executable()
        return True
    except owl.ReasonerUnavailable:
        return False


#: The marks of a test module that needs the OWL reasoners.
NEEDS_JAVA = [pytest.mark.java, pytest.mark.skipif(not have_java(), reason="needs a Java runtime")]


def online_labels(path, model):
    """The online recogniser fed a recording's chunks, and every frame's labels it gave (flush included)."""
    from vrdemo.reasoner.online import OnlineRecogniser
    from vrdemo.reasoner.recording import open_recording
    rec = open_recording(path)
    online = OnlineRecogniser(rec.header, model)
    labels = []
    for c in rec.chunks():
        labels += online.push_chunk(c)[0]
    labels += online.flush()[0]
    return online, labels


def run_cli(capsys, *argv):
    """(exit status, stdout, stderr) of ``vrdemo argv`` in this process; a parser's refusal is an exit
    status too."""
    from vrdemo.cli import main
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err
