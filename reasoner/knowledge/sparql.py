"""Read-only SPARQL over facts, task graphs and stores of them, with pyoxigraph as the engine.

rdflib evaluates property paths recursively (a ``vr:next+`` over a chain of
about a thousand steps fails with RecursionError) and is 10 to 30 times
slower, so queries run in an in-memory :class:`pyoxigraph.Store`. Users who
hold an rdflib Graph hand it over as it is; it is copied into the store.

Before anything runs, the query is tokenised (comments, strings and IRIs
skipped) and refused with a :class:`QueryError` when it is an update
(INSERT, DELETE, LOAD, CLEAR, CREATE, DROP, ...), uses ``SERVICE``, or uses a
prefix that is neither declared nor a default one. The default prefixes
(:data:`DEFAULT_PREFIXES`) are ``vr:``, ``data:``, ``rdf:``, ``rdfs:``,
``xsd:`` and ``owl:``; a query's own declaration wins.

Example queries ship in ``vrdemo/ontology/queries/*.rq`` (:func:`shipped_query`).
A query with a placeholder (``steps_depending_on.rq`` uses ``?step``) says so
in a ``# requires: ?step`` comment and is refused unbound; the caller binds it
with ``bindings={"step": "data:demo/step/7"}``, which opens the query's
pattern with a ``VALUES`` block (:func:`with_values`).

A query runs over one source (a file, a graph, a task graph) or over a
store of many demonstrations (:mod:`.store`: an on-disk Oxigraph store or a
SPARQL server), where it sees the union of every demonstration's graph, or
one of them. This module stands on the store and the vocabulary alone: an
object of another layer (a task graph) is queried as the N-Triples its layer
registered for it (:mod:`.rdf_sources`).
"""
from __future__ import annotations

import os
import re
from importlib import resources
from typing import Mapping

import pyoxigraph as ox

from .namespace import BASE, DATA
from .rdf_sources import ntriples_of
from .results_table import Shortener, tsv_table
from .store import RdfStore
from ..errors import VrdemoError

__all__ = ["QueryError", "DEFAULT_PREFIXES", "run_query", "load_store", "check_query",
           "shipped_query", "shipped_queries", "with_values", "expand_iri"]

DEFAULT_PREFIXES = {
    "vr": BASE,
    "data": str(DATA),
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "xsd": "http://www.w3.org/2001/XMLSchema#",
    "owl": "http://www.w3.org/2002/07/owl#",
}

_QUERY_FORMS = {"SELECT", "ASK", "CONSTRUCT", "DESCRIBE"}
_UPDATE_WORDS = {"INSERT", "DELETE", "LOAD", "CLEAR", "CREATE", "DROP", "COPY", "MOVE", "ADD", "WITH"}


class QueryError(VrdemoError, ValueError):
    """A query that is refused, does not parse, or a source that is not RDF.

    The message is one line.
    """


# --------------------------------------------------------------------------- lexer

_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<comment>\#[^\n]*)
  | (?P<string>'''(?:[^'\\]|\\.|'(?!''))*'''|\"\"\"(?:[^"\\]|\\.|"(?!""))*\"\"\"
               |'(?:[^'\\\n]|\\.)*'|"(?:[^"\\\n]|\\.)*")
  | (?P<iri><[^<>"{}|^`\\\x00-\x20]*>)
  | (?P<var>[?$][\w]+)
  | (?P<bnode>_:[\w.\-]*)
  | (?P<pname>(?:[A-Za-z\u00C0-\uFFFD][\w.\-]*)?:(?:[\w\-:%.]|\\.)*)
  | (?P<word>[A-Za-z_][\w]*)
  | (?P<number>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)
  | (?P<punct>\^\^|\|\||&&|!=|<=|>=|.)
""", re.VERBOSE | re.DOTALL)


def _tokens(query: str):
    """(kind, text, line, column) for every token but whitespace and comments."""
    line, col_start = 1, 0
    for m in _TOKEN.finditer(query):
        kind, text = m.lastgroup, m.group()
        if kind not in ("ws", "comment"):
            if kind == "pname":
                text = text.rstrip(".")     # "vr:Frame." ends a triple
            yield kind, text, line, m.start() - col_start + 1
        nl = text.count("\n") if kind in ("ws", "string") else 0
        if nl:
            line += nl
            col_start = m.start() + text.rindex("\n") + 1


def check_query(query: str) -> dict[str, str]:
    """Refuse what must not run; return the prefixes the query declares.

    Raises
    ------
    QueryError
        An update, a ``SERVICE`` clause, an unknown prefix, or no query form.

    Examples
    --------
    >>> check_query("PREFIX ex: <http://example.org/> SELECT * { ?s ex:p ?o }")
    {'ex': 'http://example.org/'}
    >>> check_query("# a comment\\nPREFIX x: <http://x/>\\nDROP ALL")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ...
    QueryError: refused at line 3, column 1: DROP is an update; only SELECT, ASK, CONSTRUCT and DESCRIBE queries run
    """
    toks = list(_tokens(query))
    declared: dict[str, str] = {}
    i = 0
    while i < len(toks) and toks[i][0] == "word" and toks[i][1].upper() in ("PREFIX", "BASE"):
        if toks[i][1].upper() == "PREFIX":
            if i + 2 >= len(toks) or toks[i + 1][0] != "pname" or toks[i + 2][0] != "iri":
                _, text, ln, col = toks[i]
                raise QueryError(f"syntax error at line {ln}, column {col}: PREFIX needs a name and an <IRI>")
            declared[toks[i + 1][1][:-1]] = toks[i + 2][1][1:-1]
            i += 3
        else:
            i += 2
    for kind, text, ln, col in toks:
        up = text.upper()
        if kind == "word" and up in _UPDATE_WORDS:
            raise QueryError(f"refused at line {ln}, column {col}: {up} is an update; "
                             "only SELECT, ASK, CONSTRUCT and DESCRIBE queries run")
        if kind == "word" and up == "SERVICE":
            raise QueryError(f"refused at line {ln}, column {col}: SERVICE (federated query) is not allowed")
    if i >= len(toks) or toks[i][0] != "word" or toks[i][1].upper() not in _QUERY_FORMS:
        where = f"line {toks[i][2]}, column {toks[i][3]}" if i < len(toks) else "the end"
        raise QueryError(f"syntax error at {where}: expected SELECT, ASK, CONSTRUCT or DESCRIBE")
    for kind, text, ln, col in toks[i:]:
        if kind == "pname":
            prefix = text.split(":", 1)[0]
            if prefix not in declared and prefix not in DEFAULT_PREFIXES:
                raise QueryError(f"unknown prefix '{prefix}:' at line {ln}, column {col} "
                                 f"(declare it with PREFIX {prefix}: <...>)")
    return declared


# --------------------------------------------------------------------------- store

_FORMATS = {".ttl": ox.RdfFormat.TURTLE, ".nt": ox.RdfFormat.N_TRIPLES, ".nq": ox.RdfFormat.N_QUADS,
            ".trig": ox.RdfFormat.TRIG, ".n3": ox.RdfFormat.N3, ".rdf": ox.RdfFormat.RDF_XML,
            ".owl": ox.RdfFormat.RDF_XML, ".xml": ox.RdfFormat.RDF_XML, ".jsonld": ox.RdfFormat.JSON_LD}


def load_store(source) -> ox.Store | RdfStore:
    """An in-memory pyoxigraph Store holding ``source``.

    ``source`` is a path (``.ttl``, ``.nt``, ``.nq``, ``.trig``, ``.rdf``,
    ``.owl``), an rdflib Graph, an object whose layer registered its RDF
    with :func:`~.rdf_sources.register_rdf_writer` (a plan's
    :class:`networkx.DiGraph`), or a Store or an :class:`~.store.RdfStore`
    (returned as it is).
    """
    if isinstance(source, (ox.Store, RdfStore)):
        return source
    store = ox.Store()
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        fmt = _FORMATS.get(os.path.splitext(path)[1].lower())
        if fmt is None:
            raise QueryError(f"{path}: not an RDF file name (use .ttl, .nt, .nq, .trig, .rdf or .owl)")
        if not os.path.isfile(path):
            raise QueryError(f"{path}: no such file")
        try:
            store.bulk_load(path=path, format=fmt)
        except (SyntaxError, ValueError, OSError) as e:
            first = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise QueryError(f"{path}: not RDF ({fmt.name}): {first}") from None
        return store
    from rdflib import Graph
    text = ntriples_of(source)
    if text is not None:
        store.bulk_load(text.encode("utf-8"), format=ox.RdfFormat.N_TRIPLES)
        return store
    if isinstance(source, Graph):
        # rdflib writes in hash order; sorted lines keep each subject's triples
        # together, and the store's lookups are about twice as fast for it
        lines = source.serialize(format="nt", encoding="utf-8").splitlines()
        lines.sort()
        store.bulk_load(b"\n".join(lines) + b"\n", format=ox.RdfFormat.N_TRIPLES)
        return store
    raise QueryError(f"cannot query a {type(source).__name__}: give an RDF file, an rdflib Graph, "
                     "a task graph, a Store or an RdfStore")


# --------------------------------------------------------------------------- terms

def expand_iri(value: str, prefixes: Mapping[str, str]) -> str | None:
    """The IRI ``value`` names: ``<iri>``, a full IRI, or a prefixed name of `prefixes` (else ``None``).

    >>> expand_iri("vr:Frame", DEFAULT_PREFIXES), expand_iri("plain words", DEFAULT_PREFIXES)
    ('https://w3id.org/vrdemo/ontology#Frame', None)
    """
    if value.startswith("<") and value.endswith(">"):
        return value[1:-1]
    if re.match(r"^(https?|urn|file|mailto):", value):
        return value
    if ":" in value:
        p, local = value.split(":", 1)
        if p in prefixes:
            return prefixes[p] + local
    return None


def _to_term(value, prefixes):
    """A pyoxigraph term for a binding: rdflib terms, IRIs, prefixed names, numbers, strings."""
    if isinstance(value, (ox.NamedNode, ox.Literal, ox.BlankNode)):
        return value
    try:
        from rdflib import BNode, Literal, URIRef
        if isinstance(value, URIRef):
            return ox.NamedNode(str(value))
        if isinstance(value, BNode):
            return ox.BlankNode(str(value))
        if isinstance(value, Literal):
            if value.language:
                return ox.Literal(str(value), language=value.language)
            if value.datatype:
                return ox.Literal(str(value), datatype=ox.NamedNode(str(value.datatype)))
            return ox.Literal(str(value))
    except ImportError:     # pragma: no cover
        pass
    if isinstance(value, bool):
        return ox.Literal("true" if value else "false", datatype=ox.NamedNode(DEFAULT_PREFIXES["xsd"] + "boolean"))
    if isinstance(value, int):
        return ox.Literal(str(value), datatype=ox.NamedNode(DEFAULT_PREFIXES["xsd"] + "integer"))
    if isinstance(value, float):
        return ox.Literal(repr(value), datatype=ox.NamedNode(DEFAULT_PREFIXES["xsd"] + "double"))
    if isinstance(value, str):
        iri = expand_iri(value, prefixes)
        return ox.NamedNode(iri) if iri is not None else ox.Literal(value)
    raise QueryError(f"cannot bind a {type(value).__name__} ({value!r})")


# --------------------------------------------------------------------------- run

def run_query(source, query: str, fmt: str = "table", bindings: Mapping[str, object] | None = None,
              graph: str | None = None) -> str:
    """Run a read-only SPARQL query and return its answer as text.

    Parameters
    ----------
    source : str, os.PathLike, rdflib.Graph, pyoxigraph.Store or RdfStore
        An RDF file (by extension), a graph, a store, or a store of
        demonstrations (:class:`~.store.LocalStore`,
        :class:`~.store.EndpointStore`), queried over the union of its
        graphs: every demonstration stored.
    query : str
        SPARQL 1.1 query; the default prefixes need no declaration.
    fmt : {"table", "csv", "json"}
        Aligned text table (IRIs shortened with the prefixes), SPARQL CSV, or
        SPARQL JSON results. CONSTRUCT and DESCRIBE always give N-Triples.
    bindings : dict, optional
        Variable name (without ``?``) -> value, pre-bound before the query
        runs: an rdflib term, ``"<iri>"``, a full ``http(s)://`` IRI, a
        prefixed name (``"data:demo/step/3"``), an int, float or bool, or a
        plain string (a literal).
    graph : str, optional
        With a store of demonstrations: the IRI of the one graph to query
        (:func:`~.store.graph_iri` of a demonstration) instead of the union.

    Returns
    -------
    str

    Raises
    ------
    QueryError
        Refused query, syntax error (with its line and column), unknown
        prefix, bad source.

    Examples
    --------
    >>> from rdflib import Graph, URIRef
    >>> from vrdemo.reasoner.knowledge.namespace import VR
    >>> g = Graph(); _ = g.add((URIRef(DATA + "demo/step/0"), VR.next, URIRef(DATA + "demo/step/1")))
    >>> print(run_query(g, "SELECT ?a ?b { ?a vr:next ?b }"), end="")
    a                 b
    ----------------  ----------------
    data:demo/step/0  data:demo/step/1
    (1 row)
    """
    if fmt not in ("table", "csv", "json"):
        raise QueryError(f"unknown output format {fmt!r} (use table, csv or json)")
    declared = check_query(query)
    for var in _required(query):
        if not bindings or not any(k.lstrip("?$") == var for k in bindings):
            raise QueryError(f"this query needs ?{var} bound: give --bind {var}=IRI "
                             f"(e.g. --bind {var}=data:demo/step/3)")
    store = load_store(source)
    if graph is not None and not isinstance(store, RdfStore):
        raise QueryError("a graph to query is given only with a store of demonstrations")
    defaults = {p: ns for p, ns in DEFAULT_PREFIXES.items() if p not in declared}
    prefixes = {**DEFAULT_PREFIXES, **declared}
    text = query
    if bindings:
        text = with_values(query, {k.lstrip("?$"): _to_term(v, prefixes) for k, v in bindings.items()})
    try:
        if isinstance(store, RdfStore):
            result = store.query(text, prefixes=defaults, graph=graph)
        else:
            result = store.query(text, prefixes=defaults)
    except SyntaxError as e:
        if text is not query:
            try:            # report the position in the query as it was written
                ox.Store().query(query, prefixes=defaults)
            except SyntaxError as e0:
                e = e0
            except Exception:       # noqa: BLE001 - it parsed: keep the first error
                pass
        raise QueryError(_syntax_message(str(e))) from None
    except VrdemoError:                             # a store's own one line (an endpoint down)
        raise
    except (OSError, RuntimeError, ValueError) as e:
        raise QueryError(f"query failed: {str(e).splitlines()[0]}") from None
    if isinstance(result, ox.QueryBoolean):
        if fmt == "table":
            return ("true" if bool(result) else "false") + "\n"
        return result.serialize(format=_RESULTS[fmt]).decode("utf-8")
    if isinstance(result, ox.QueryTriples):
        return result.serialize(format=ox.RdfFormat.N_TRIPLES).decode("utf-8")
    if isinstance(result, list):                    # an endpoint's triples
        return ox.serialize(result, format=ox.RdfFormat.N_TRIPLES).decode("utf-8")
    if fmt != "table":
        return result.serialize(format=_RESULTS[fmt]).decode("utf-8")
    names = [v.value for v in result.variables]
    # SPARQL TSV is written by the engine in one go, and is read back column
    # by column, converting each distinct cell once (answers repeat terms):
    # several times faster than reading each solution's terms
    text = result.serialize(format=ox.QueryResultsFormat.TSV).decode("utf-8")
    return tsv_table(text, names, Shortener(prefixes))


_RESULTS = {"csv": ox.QueryResultsFormat.CSV, "json": ox.QueryResultsFormat.JSON}


def _required(query: str) -> list[str]:
    """Variables a query declares it needs bound, in ``# requires: ?a ?b`` comment lines."""
    out = []
    for line in query.splitlines():
        line = line.strip()
        if line.startswith("#") and line[1:].strip().lower().startswith("requires:"):
            out += [v.lstrip("?$") for v in line.split(":", 1)[1].split()]
    return out


def with_values(query: str, bindings: Mapping[str, object]) -> str:
    """The query with its variables bound: a ``VALUES`` block opening its pattern.

    ``bindings`` maps a variable name (without ``?``) to a pyoxigraph term.
    The block goes right after the ``{`` of the query's WHERE pattern (after
    the template of a CONSTRUCT), so the values are joined in the same group
    as the query's own patterns and filters, and the engine plans around them.
    (pyoxigraph's ``substitutions`` plans as if the variable were free: a
    path query bound that way ran 1,000 times slower.) A pattern that is
    only a sub-select is wrapped in a group. The query's text is otherwise
    unchanged, and the result is as a pre-bound variable gives it.

    Raises
    ------
    QueryError
        A name that is not a variable's, a blank node to bind (a query cannot
        name one), or a query with no pattern to bind in (``DESCRIBE <iri>``).

    Examples
    --------
    >>> print(with_values("SELECT ?d WHERE { ?d vr:dependsOn+ ?step }", {"step": ox.NamedNode("http://x/s1")}))
    SELECT ?d WHERE { VALUES (?step) { (<http://x/s1>) } ?d vr:dependsOn+ ?step }
    """
    for name, term in bindings.items():
        if not re.fullmatch(r"\w+", name):
            raise QueryError(f"cannot bind {name!r}: not a variable name (letters, digits and _)")
        if isinstance(term, ox.BlankNode):
            raise QueryError(f"cannot bind ?{name} to a blank node (a query cannot name one)")
    toks = [(m.lastgroup, m.group(), m.start()) for m in _TOKEN.finditer(query)
            if m.lastgroup not in ("ws", "comment")]
    i = next((k for k, t in enumerate(toks) if t[0] == "word" and t[1].upper() in _QUERY_FORMS), len(toks))
    if i < len(toks) and toks[i][1].upper() == "CONSTRUCT" and i + 1 < len(toks) and toks[i + 1][1] == "{":
        i = _matching(toks, i + 1)          # skip the template
    open_ = next((k for k in range(i, len(toks)) if toks[k][1] == "{"), None)
    if open_ is None:
        raise QueryError("cannot bind variables: the query has no WHERE pattern")
    names = " ".join(f"?{n}" for n in bindings)
    block = f"VALUES ({names}) {{ ({' '.join(str(t) for t in bindings.values())}) }}"
    at = toks[open_][2] + 1
    if open_ + 1 < len(toks) and toks[open_ + 1][0] == "word" and toks[open_ + 1][1].upper() == "SELECT":
        end = toks[_matching(toks, open_)][2]
        return f"{query[:at]} {block} {{{query[at:end]}}} {query[end:]}"
    return f"{query[:at]} {block}{query[at:]}"


def _matching(toks, k: int) -> int:
    """Index of the ``}`` that closes the ``{`` at token ``k`` (or the last token)."""
    depth = 0
    for j in range(k, len(toks)):
        if toks[j][1] == "{":
            depth += 1
        elif toks[j][1] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(toks) - 1


def _syntax_message(msg: str) -> str:
    """One line: ``syntax error at line L, column C: <what was expected>``."""
    first = " ".join(msg.split())
    m = re.match(r"error at (\d+):(\d+):\s*(.*)", first)
    if m:
        line, col, rest = m.groups()
        if len(rest) > 120:
            rest = rest[:117] + "..."
        return f"syntax error at line {line}, column {col}: {rest}"
    return f"syntax error: {first[:160]}"


# --------------------------------------------------------------------------- shipped

def shipped_queries() -> list[str]:
    """Names of the example queries in ``vrdemo/ontology/queries/`` (without ``.rq``)."""
    folder = resources.files("vrdemo.ontology").joinpath("queries")
    return sorted(p.name[:-3] for p in folder.iterdir() if p.name.endswith(".rq"))


def shipped_query(name: str) -> str:
    """Text of a shipped example query, by name (``"time_per_activity"``)."""
    name = name[:-3] if name.endswith(".rq") else name
    p = resources.files("vrdemo.ontology").joinpath("queries", name + ".rq")
    if not p.is_file():
        raise QueryError(f"no shipped query {name!r} (known: {', '.join(shipped_queries())})")
    return p.read_text(encoding="utf-8")
