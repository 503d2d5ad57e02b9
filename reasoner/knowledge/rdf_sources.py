"""Objects other layers know how to write as RDF, for the knowledge layer to read.

The knowledge layer (SPARQL, the store) stands on the vocabulary alone and
never imports the layers above it. A layer that has its own objects to
query (the task graph's :class:`networkx.DiGraph`) registers how to write
one as N-Triples text when it is imported; :func:`ntriples_of` finds that
writer for an object, or says there is none.

>>> class Note: pass
>>> register_rdf_writer(Note, lambda n: "<urn:x:note> <urn:x:says> \\"hi\\" .\\n")
>>> ntriples_of(Note())
'<urn:x:note> <urn:x:says> "hi" .\\n'
>>> ntriples_of(3) is None
True
"""
from __future__ import annotations

from typing import Callable

__all__ = ["register_rdf_writer", "ntriples_of"]

#: (kind, writer) pairs, the latest registration first.
_WRITERS: list[tuple[type, Callable[[object], str]]] = []


def register_rdf_writer(kind: type, writer: Callable[[object], str]) -> None:
    """Say how an object of ``kind`` becomes N-Triples text (``writer(obj) -> str``); a later call wins."""
    _WRITERS[:] = [(k, w) for k, w in _WRITERS if k is not kind]
    _WRITERS.insert(0, (kind, writer))


def ntriples_of(obj) -> str | None:
    """``obj`` as N-Triples text by the writer registered for its kind, or ``None`` when none is."""
    for kind, writer in _WRITERS:
        if isinstance(obj, kind):
            return writer(obj)
    return None
