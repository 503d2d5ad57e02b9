"""A persistent RDF store of demonstrations: an on-disk Oxigraph store, or a SPARQL 1.1 server.

One named graph a demonstration, :func:`graph_iri` of its recording's name
(``data:truss_p1/graph``); loading a demonstration again replaces its graph.
Queries run over the union of every graph (every stored demonstration at
once) or over one graph.

Two stores share one small interface (:class:`RdfStore`):

:class:`LocalStore`
    a folder holding an embedded Oxigraph store (``pyoxigraph.Store(path)``,
    RocksDB files); nothing to start. Loading is staged in memory and
    written by :meth:`~LocalStore.commit`. A folder another
    process writes to is locked: opened for writing a second time it is one
    line of :class:`StoreError`, as is a folder that cannot be written.
    Queries open it read only (:meth:`LocalStore.open_read_only`), so they
    run while a load holds the lock, and in a folder the user cannot write.
:class:`EndpointStore`
    any SPARQL 1.1 server: graphs are loaded through the Graph Store
    Protocol (HTTP ``PUT`` replaces ``<endpoint>/store?graph=IRI``, ``POST``
    adds to it) and queried through the SPARQL Protocol
    (``<endpoint>/query``); both paths are what ``oxigraph serve`` offers,
    and either can be set for another server. A query over the union asks
    for it with Oxigraph's ``union-default-graph`` parameter; another server
    must take its default graph as the union of its named graphs (RDF4J,
    GraphDB and Virtuoso do; Fuseki with ``unionDefaultGraph``). Credentials
    come from the environment (:data:`ENV_USER` and :data:`ENV_PASSWORD`,
    or :data:`ENV_TOKEN`) or a netrc file, never from the URL, and are never
    shown: every message says the endpoint without them.

The URL-encoded HTTP is the standard library's (``urllib``), with a
timeout on every request and redirects refused (a redirect would carry the
credentials elsewhere).
"""
from __future__ import annotations

import base64
import os
import re
from pathlib import Path
from typing import Mapping, NamedTuple
from urllib.parse import quote, unquote, urlsplit

import pyoxigraph as ox

from ..errors import VrdemoError
from .facts import resource_iri
from .namespace import BASE, DATA

__all__ = ["StoreError", "RdfStore", "LocalStore", "EndpointStore", "RdfSource", "graph_iri", "demonstration_of",
           "read_rdf_source", "check_store_folder", "Stored", "gather_sources", "store_demonstrations",
           "RDF_FORMATS", "ENV_USER", "ENV_PASSWORD", "ENV_TOKEN"]

#: The environment variables an endpoint's credentials come from (HTTP Basic, or a bearer token).
ENV_USER, ENV_PASSWORD, ENV_TOKEN = "VRDEMO_ENDPOINT_USER", "VRDEMO_ENDPOINT_PASSWORD", "VRDEMO_ENDPOINT_TOKEN"
#: The RDF files a demonstration's graph is read from, by extension (graphs: no N-Quads or TriG,
#: whose own graphs would not be the demonstration's; no .xml, a plan's behaviour tree).
RDF_FORMATS = {".ttl": ox.RdfFormat.TURTLE, ".nt": ox.RdfFormat.N_TRIPLES, ".n3": ox.RdfFormat.N3,
               ".rdf": ox.RdfFormat.RDF_XML, ".owl": ox.RdfFormat.RDF_XML, ".jsonld": ox.RdfFormat.JSON_LD}
#: What ends a named graph's IRI after the demonstration's name.
GRAPH_SUFFIX = "graph"
#: Staged N-Quads written out once they reach this size (bytes), to bound memory on big facts.
_STAGE_LIMIT = 256 << 20
_CREDENTIALS_HINT = (f"set {ENV_USER} and {ENV_PASSWORD} (or {ENV_TOKEN}) in the environment, "
                     "or give the host a line in ~/.netrc")


class StoreError(VrdemoError, ValueError):
    """A store that cannot be opened, written or reached; the message is one line, without credentials."""


# --------------------------------------------------------------------------- names

def graph_iri(rec_id: str) -> str:
    """The named graph of one demonstration: ``data:<rec_id>/graph``, the name percent-encoded.

    >>> graph_iri("truss_p1")
    'https://w3id.org/vrdemo/data/truss_p1/graph'
    """
    return resource_iri(rec_id, GRAPH_SUFFIX)


def demonstration_of(iri: str) -> str | None:
    """The demonstration a graph IRI names (:func:`graph_iri` read back), else ``None``.

    >>> demonstration_of(graph_iri("rod test")), demonstration_of("http://example.org/g")
    ('rod test', None)
    """
    head, tail = str(DATA), "/" + GRAPH_SUFFIX
    if iri.startswith(head) and iri.endswith(tail) and len(iri) > len(head) + len(tail):
        middle = iri[len(head):-len(tail)]
        if "/" not in middle:
            return unquote(middle)
    return None


def _one_line(e) -> str:
    text = str(e).strip()
    return " ".join(text.splitlines()[0].split()) if text else type(e).__name__


class RdfSource(NamedTuple):
    """One demonstration's triples read from a file: its name, what they are, the N-Triples."""

    demonstration: str
    kinds: frozenset          # "facts" (a vr:Recording), "plan" (a vr:TaskGraph), or both
    ntriples: bytes


def read_rdf_source(path) -> RdfSource:
    """The demonstration an RDF file holds the facts or plan of, and its triples.

    The demonstration is the name of the file's ``vr:Recording``
    (``data:<name>``, what ``vrdemo reason --facts`` writes) or of its
    ``vr:TaskGraph`` (``data:<name>/taskgraph``, a plan's). The triples come
    back as N-Triples, one a line, as Oxigraph writes them.

    Raises
    ------
    StoreError
        Not an RDF file name, no such file, not RDF, or a file naming no
        demonstration or several.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    fmt = RDF_FORMATS.get(ext)
    if ext == ".json":
        raise StoreError(f"{path}: a plan's JSON is not RDF; give the plan as .ttl or .nt "
                         f"(vrdemo reason REC --taskgraph plan.ttl), or the recording itself")
    if fmt is None:
        raise StoreError(f"{path}: not an RDF graph file name (use .ttl, .nt, .n3, .rdf, .owl or .jsonld), "
                         f"nor a recording (.jsonl, .jsonl.gz)")
    if os.path.isdir(path):
        raise StoreError(f"{path}: is a folder; give RDF files, recordings, or a folder of them")
    if not os.path.isfile(path):
        raise StoreError(f"{path}: no such file")
    staged = ox.Store()
    try:
        staged.bulk_load(path=path, format=fmt)
    except (SyntaxError, ValueError, OSError) as e:
        raise StoreError(f"{path}: not RDF ({fmt.name}): {_one_line(e)}") from None
    found = _demonstrations_in(staged)
    if not found:
        raise StoreError(f"{path}: names no demonstration (no vr:Recording or vr:TaskGraph under "
                         f"{DATA}); give facts (vrdemo reason --facts) or a plan (--taskgraph)")
    if len(found) > 1:
        shown = ", ".join(sorted(found)[:3]) + (", ..." if len(found) > 3 else "")
        raise StoreError(f"{path}: holds {len(found)} demonstrations ({shown}); give one file a demonstration")
    (name, kinds), = found.items()
    return RdfSource(name, frozenset(kinds), staged.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=ox.DefaultGraph()))


def _demonstrations_in(store: ox.Store) -> dict[str, set[str]]:
    """``{demonstration: {"facts", "plan"}}``: the recordings and task graphs ``store`` names."""
    found: dict[str, set[str]] = {}
    q = f"SELECT ?x ?kind {{ VALUES ?kind {{ <{BASE}Recording> <{BASE}TaskGraph> }} ?x a ?kind }}"
    for sol in store.query(q):
        iri, plan = sol["x"], sol["kind"].value.endswith("TaskGraph")
        if not isinstance(iri, ox.NamedNode) or not iri.value.startswith(str(DATA)):
            continue
        rest = iri.value[len(str(DATA)):]
        if plan:
            if not rest.endswith("/taskgraph"):
                continue
            rest = rest[:-len("/taskgraph")]
        if rest and "/" not in rest:
            found.setdefault(unquote(rest), set()).add("plan" if plan else "facts")
    return found


def _quads(ntriples: bytes, graph: str) -> bytes:
    """One graph's N-Triples as N-Quads in ``graph``."""
    if ntriples and not ntriples.endswith(b"\n"):
        ntriples += b"\n"
    tag = f" <{graph}> .\n".encode()
    out = ntriples.replace(b" .\n", tag)
    if out.count(tag) != ntriples.count(b"\n"):       # not one triple a line as Oxigraph writes: re-read
        staged = ox.Store()
        staged.bulk_load(ntriples, format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(graph))
        out = staged.dump(format=ox.RdfFormat.N_QUADS)
    return out


# --------------------------------------------------------------------------- the interface

class RdfStore:
    """What both stores do: load or replace a named graph, list graphs, query the union or one graph.

    ``where`` names the store in messages (a folder, or the endpoint's URL,
    which never holds credentials). Use it as a context manager, or call
    :meth:`close`; loads take effect at :meth:`commit` (a local store) or
    at once (an endpoint).
    """

    where: str = ""

    def load(self, graph: str, ntriples: bytes, *, replace: bool = True) -> None:
        """Put N-Triples into the named graph ``graph``: replacing what it held (``replace``) or added to it."""
        raise NotImplementedError

    def commit(self) -> None:
        """Write what was loaded (nothing to do where loads take effect at once)."""

    def graphs(self) -> list[str]:
        """The named graphs' IRIs, sorted."""
        raise NotImplementedError

    def demonstrations(self) -> list[str]:
        """The demonstrations stored (graphs named by :func:`graph_iri`), sorted."""
        return sorted(d for d in map(demonstration_of, self.graphs()) if d is not None)

    def query(self, text: str, prefixes: Mapping[str, str] | None = None, graph: str | None = None):
        """Run a SPARQL query over the union of the graphs, or over ``graph`` alone.

        Returns what :meth:`pyoxigraph.Store.query` does (solutions, a boolean,
        or triples: a list of them from an endpoint); raises ``SyntaxError``
        for a query that does not parse, as pyoxigraph does.
        """
        raise NotImplementedError

    def close(self) -> None:
        """Let go of the store (an uncommitted load is dropped)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class Stored(NamedTuple):
    """What :func:`store_demonstrations` did: each demonstration's files, and whether it was replaced."""

    demonstration: str
    sources: tuple
    replaced: bool


def gather_sources(sources) -> dict[str, list]:
    """``(path, RdfSource)`` pairs grouped by demonstration, in the order first given: a demonstration's
    plan and facts from two files share its graph; two plans (or two facts files) of one demonstration
    are refused. Nothing is written: call it before opening the store."""
    graphs: dict[str, list] = {}
    for path, src in sources:
        for other, kinds, _ in graphs.get(src.demonstration, []):
            both = src.kinds & kinds
            if both:
                raise StoreError(f"{path}: demonstration {src.demonstration} is also in {other} (both its "
                                 f"{' and '.join(sorted(both))}); give each demonstration's plan and facts "
                                 f"once, or rename one recording")
        graphs.setdefault(src.demonstration, []).append((str(path), src.kinds, src.ntriples))
    return graphs


def store_demonstrations(store: "RdfStore", graphs: dict[str, list]) -> tuple[list[Stored], int]:
    """Put the demonstrations :func:`gather_sources` grouped into ``store``, one named graph each
    (:func:`graph_iri`), replacing a graph stored before. Returns what was stored, in order, and how
    many demonstrations the store now holds."""
    before = set(store.demonstrations())
    for name, parts in graphs.items():
        store.load(graph_iri(name), b"".join(nt for _, _, nt in parts))
    store.commit()
    done = [Stored(name, tuple(p for p, _, _ in parts), name in before) for name, parts in graphs.items()]
    return done, len(store.demonstrations())


# --------------------------------------------------------------------------- on disk

def _is_store_folder(path: Path) -> bool:
    return (path / "CURRENT").is_file() and any(path.glob("OPTIONS-*"))


def _not_writable(where: str) -> str:
    return (f"{where}: cannot write the store here (permission denied); give a folder you can "
            f"write (vrdemo query --store {where} still reads it)")


def check_store_folder(path) -> None:
    """Refuse, before any work and writing nothing, a folder a store cannot be made or written in.

    A store folder, an empty folder, or a new folder in an existing one is
    accepted; a file, a folder of other files, a missing parent or a folder
    that cannot be written is a :class:`StoreError`.
    """
    where, p = str(path), Path(path)
    if p.exists() and not p.is_dir():
        raise StoreError(f"{where}: is a file, not a store folder; give a folder (made if missing)")
    if p.is_dir():
        if any(p.iterdir()) and not _is_store_folder(p):
            raise StoreError(f"{where}: the folder holds other files and no store; give an empty "
                             f"or new folder for the store")
        target = p
    else:
        target = p.resolve().parent
        if not target.is_dir():
            raise StoreError(f"{where}: folder {target} does not exist")
    if not os.access(target, os.W_OK | os.X_OK):
        raise StoreError(_not_writable(where))


class LocalStore(RdfStore):
    """An embedded Oxigraph store in a folder (made when missing; its parent must exist).

    Opened for writing, the folder is locked against every other writer;
    :meth:`open_read_only` opens it for queries alone, without the lock.
    A folder that holds other files, and is no store, is refused (a store
    never writes among the user's files).
    """

    def __init__(self, path, *, read_only: bool = False):
        self.path = Path(path)
        self.where = str(path)
        self.read_only = read_only
        self._staged: list[bytes] = []
        self._staged_size = 0
        self._replace: set[str] = set()
        self._closed = False
        if read_only:
            if not self.path.is_dir() or not _is_store_folder(self.path):
                raise StoreError(f"{self.where}: no store here (vrdemo store SOURCES --store {self.where} makes one)")
            try:
                self._store = ox.Store.read_only(str(self.path))
            except OSError as e:
                raise StoreError(f"{self.where}: cannot open the store to read it: {_one_line(e)}") from None
            return
        check_store_folder(self.path)
        try:
            self._store = ox.Store(str(self.path))
        except OSError as e:
            raise StoreError(self._open_failure(e)) from None

    @classmethod
    def open_read_only(cls, path) -> "LocalStore":
        """The store in ``path``, for queries only (no lock: a load may run meanwhile)."""
        return cls(path, read_only=True)

    def _open_failure(self, e: OSError) -> str:
        text = str(e)
        low = text.lower()
        if "lock" in low:
            return (f"{self.where}: the store is in use by another process (a vrdemo store still "
                    f"running?); wait for it to end, or give another --store")
        if "permission denied" in low or "read-only file system" in low:
            return _not_writable(self.where)
        if "no space" in low:
            return f"{self.where}: no space left on the device for the store"
        return f"{self.where}: cannot open the store: {_one_line(e)}"

    def _writable(self) -> ox.Store:
        if self.read_only:
            raise StoreError(f"{self.where}: opened to read only; open it without read_only to load")
        return self._store

    def load(self, graph: str, ntriples: bytes, *, replace: bool = True) -> None:
        self._writable()
        if replace:
            self._replace.add(graph)
        self._staged.append(_quads(ntriples, graph))
        self._staged_size += len(self._staged[-1])
        if self._staged_size >= _STAGE_LIMIT:
            self.commit()

    def commit(self) -> None:
        """Drop the graphs being replaced, then write every staged graph."""
        store = self._writable()
        try:
            present = {g.value for g in store.named_graphs()}
            for g in sorted(self._replace & present):
                store.remove_graph(ox.NamedNode(g))
            self._replace.clear()
            staged, self._staged, self._staged_size = self._staged, [], 0
            for data in staged:
                # load, not bulk_load: the same write costs about twice as long, and the store it
                # leaves answers the shipped queries two to three times as fast (docs/store.md)
                store.load(data, format=ox.RdfFormat.N_QUADS)
            store.flush()
        except OSError as e:
            raise StoreError(self._open_failure(e)) from None

    def graphs(self) -> list[str]:
        return sorted(g.value for g in self._store.named_graphs() if isinstance(g, ox.NamedNode))

    def triples(self) -> dict[str, int]:
        """How many triples each named graph holds."""
        q = "SELECT ?g (COUNT(*) AS ?n) { GRAPH ?g { ?s ?p ?o } } GROUP BY ?g"
        return {sol["g"].value: int(sol["n"].value) for sol in self._store.query(q)}

    def query(self, text, prefixes=None, graph=None):
        if graph is None:
            return self._store.query(text, prefixes=dict(prefixes or {}), use_default_graph_as_union=True)
        return self._store.query(text, prefixes=dict(prefixes or {}), default_graph=ox.NamedNode(graph))

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._staged, self._replace = [], set()
            del self._store


# --------------------------------------------------------------------------- an endpoint

def _credentials(host: str, environ: Mapping[str, str], netrc_path: str | None) -> tuple[str | None, list[str]]:
    """``(Authorization header value or None, the secrets never to show)``."""
    token = environ.get(ENV_TOKEN)
    user, password = environ.get(ENV_USER), environ.get(ENV_PASSWORD)
    if token:
        return f"Bearer {token}", [token]
    if password and not user:
        raise StoreError(f"{ENV_PASSWORD} is set but {ENV_USER} is not: set both (or {ENV_TOKEN})")
    if user:
        return _basic(user, password or ""), [s for s in (password,) if s]
    path = netrc_path or environ.get("NETRC") or os.path.join(os.path.expanduser("~"), ".netrc")
    if not os.path.isfile(path):
        return None, []
    import netrc
    try:
        entry = netrc.netrc(path).authenticators(host)
    except netrc.NetrcParseError as e:            # its message may quote the file: say only where
        raise StoreError(f"{path}: cannot read it as a netrc file (line {e.lineno}); mend it or set "
                         f"{ENV_USER} and {ENV_PASSWORD}") from None
    except OSError as e:
        raise StoreError(f"{path}: cannot read it ({e.strerror or 'read error'})") from None
    if not entry:
        return None, []
    login, _, password = entry
    return _basic(login or "", password or ""), [s for s in (password,) if s]


def _basic(user: str, password: str) -> str:
    return "Basic " + base64.b64encode(f"{user}:{password}".encode("utf-8")).decode("ascii")


def _join(base: str, path: str) -> str:
    """``path`` under the endpoint (``query`` -> ``<base>/query``); an absolute URL as it is; ``""``: the base."""
    if re.match(r"^https?://", path):
        return path
    return base + ("/" + path.strip("/") if path.strip("/") else "")


class EndpointStore(RdfStore):
    """A SPARQL 1.1 server: the Graph Store Protocol to load, the SPARQL Protocol to query.

    Parameters
    ----------
    url : str
        The server's address, e.g. ``http://127.0.0.1:7878`` for ``oxigraph
        serve``; ``http`` or ``https``, and no credentials in it.
    query_path, store_path : str
        Where the SPARQL query service and the Graph Store Protocol service
        are, under ``url`` (or absolute URLs): Oxigraph's ``query`` and
        ``store`` by default (Fuseki: ``ds/query`` and ``ds/data`` under the
        server; GraphDB: ``""`` and ``rdf-graphs/service`` under the
        repository).
    timeout : float
        Seconds every request may take.
    environ : mapping, optional
        Where the credentials are read (the process environment by default).
    netrc_path : str, optional
        A netrc file to read when the environment holds no credentials
        (default: ``$NETRC``, else ``~/.netrc``), by the URL's host name.
    """

    def __init__(self, url: str, *, query_path: str = "query", store_path: str = "store",
                 timeout: float = 30.0, environ: Mapping[str, str] | None = None, netrc_path: str | None = None):
        parts = urlsplit(url)
        shown = self._shown(url, parts)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise StoreError(f"--endpoint {shown}: give the server's http:// or https:// address "
                             f"(e.g. http://127.0.0.1:7878)")
        if parts.username is not None or parts.password is not None:
            raise StoreError(f"--endpoint {shown}: credentials in the address are refused (a command line "
                             f"is seen in the shell's history and the process list); {_CREDENTIALS_HINT}")
        self.base = url.rstrip("/")
        self.where = self.base
        self.host = parts.hostname
        self.query_url = _join(self.base, query_path)
        self.store_url = _join(self.base, store_path)
        self.timeout = float(timeout)
        self._auth, self._secrets = _credentials(parts.hostname, os.environ if environ is None else environ,
                                                 netrc_path)
        if self._auth:
            self._secrets.append(self._auth.split(" ", 1)[1])
        self.sends_credentials = self._auth is not None
        self.plain_http = parts.scheme == "http" and self.host not in ("127.0.0.1", "localhost", "::1")

    @staticmethod
    def _shown(url: str, parts) -> str:
        """The URL as messages show it: any ``user:password@`` left out."""
        if parts.username is None and parts.password is None:
            return url
        netloc = parts.netloc.rsplit("@", 1)[1]
        return parts._replace(netloc=netloc).geturl()

    def _scrub(self, text: str) -> str:
        for s in self._secrets:
            if s:
                text = text.replace(s, "***")
        return text

    def _request(self, url: str, *, method: str, body: bytes | None = None, headers: Mapping[str, str] = (),
                 ok=(200, 201, 204)) -> tuple[int, str, bytes]:
        """``(status, content type, body)``; a :class:`StoreError` in one line for anything else."""
        import socket
        import urllib.error
        import urllib.request

        class _NoRedirect(urllib.request.HTTPRedirectHandler):
            def redirect_request(self, *a, **kw):         # credentials never follow a redirect
                return None

        req = urllib.request.Request(url, data=body, method=method, headers=dict(headers))
        if self._auth:
            req.add_unredirected_header("Authorization", self._auth)
        opener = urllib.request.build_opener(_NoRedirect)
        try:
            with opener.open(req, timeout=self.timeout) as r:
                return r.status, r.headers.get("Content-Type", ""), r.read()
        except urllib.error.HTTPError as e:
            try:
                text = e.read().decode("utf-8", "replace")
            except (OSError, ValueError):
                text = ""
            raise self._http_failure(e.code, text, e.headers.get("Location", "") if e.headers else "",
                                         url) from None
        except urllib.error.URLError as e:
            raise StoreError(self._unreachable(e.reason)) from None
        except (socket.timeout, TimeoutError) as e:
            raise StoreError(self._unreachable(e)) from None
        except OSError as e:                     # reset, closed while reading
            raise StoreError(self._unreachable(e)) from None

    def _unreachable(self, reason) -> str:
        import socket
        import ssl
        if isinstance(reason, ConnectionRefusedError):
            why = "connection refused"
        elif isinstance(reason, (socket.timeout, TimeoutError)):
            why = f"no answer within {self.timeout:g} s"
        elif isinstance(reason, socket.gaierror):
            why = f"unknown host {self.host}"
        elif isinstance(reason, ssl.SSLError):
            why = f"TLS failed: {getattr(reason, 'reason', None) or _one_line(reason)}"
        elif isinstance(reason, OSError):
            why = reason.strerror or _one_line(reason)
        else:
            why = _one_line(reason)
        return self._scrub(f"cannot reach the SPARQL endpoint {self.where} ({why}): start the server, "
                           f"or check --endpoint")

    def _http_failure(self, code: int, text: str, location: str, url: str) -> StoreError:
        first = " ".join(text.strip().splitlines()[0].split())[:160] if text.strip() else ""
        if 300 <= code < 400:
            where = self._shown(location, urlsplit(location)) if location else "another address"
            msg = (f"the SPARQL endpoint {self.where} answered with a redirect (HTTP {code}) to {where}: "
                   f"give that address as --endpoint")
        elif code in (401, 403):
            given = "refused the credentials given" if self._auth else "needs credentials"
            msg = f"the SPARQL endpoint {self.where} {given} (HTTP {code}): {_CREDENTIALS_HINT} for {self.host}"
        elif code == 404:
            msg = (f"the SPARQL endpoint {self.where} has no service at {url.split('?')[0]} (HTTP 404): check --endpoint "
                   f"(a server other than Oxigraph: --query-path, --store-path)")
        else:
            msg = f"the SPARQL endpoint {self.where} answered HTTP {code}" + (f": {first}" if first else "")
        return StoreError(self._scrub(msg))

    def ping(self) -> None:
        """Ask the server the emptiest query: a :class:`StoreError` when it is down or refuses."""
        self._select("ASK {}")

    def _select(self, text: str, params: Mapping[str, object] | None = None) -> tuple[str, bytes]:
        from urllib.parse import urlencode
        body = urlencode({"query": text, **(params or {})}, doseq=True).encode("utf-8")
        _, ctype, data = self._request(self.query_url, method="POST", body=body, headers={
            "Content-Type": "application/x-www-form-urlencoded",
            "Accept": "application/sparql-results+json, application/n-triples;q=0.9"})
        return ctype, data

    def load(self, graph: str, ntriples: bytes, *, replace: bool = True) -> None:
        url = f"{self.store_url}{'&' if '?' in self.store_url else '?'}graph={quote(graph, safe='')}"
        self._request(url, method="PUT" if replace else "POST", body=ntriples,
                      headers={"Content-Type": "application/n-triples"})

    def graphs(self) -> list[str]:
        _, data = self._select("SELECT DISTINCT ?g WHERE { GRAPH ?g { } }")
        res = self._results(data, "application/sparql-results+json")
        return sorted(sol["g"].value for sol in res if isinstance(sol["g"], ox.NamedNode))

    def query(self, text, prefixes=None, graph=None):
        prefixes = dict(prefixes or {})
        ox.Store().query(text, prefixes=prefixes)           # a syntax error said as the local store says it
        declared = "".join(f"PREFIX {p}: <{ns}>\n" for p, ns in prefixes.items())
        params = {"default-graph-uri": graph} if graph else {"union-default-graph": ""}
        ctype, data = self._select(declared + text, params)
        return self._results(data, ctype)

    def _results(self, data: bytes, ctype: str):
        ctype = ctype.split(";")[0].strip().lower()
        try:
            if ctype in ("application/n-triples", "text/plain"):
                return list(ox.parse(data, format=ox.RdfFormat.N_TRIPLES))
            if ctype in ("text/turtle", "application/x-turtle"):
                return list(ox.parse(data, format=ox.RdfFormat.TURTLE))
            return ox.parse_query_results(data, format=ox.QueryResultsFormat.JSON)
        except (SyntaxError, ValueError) as e:
            raise StoreError(self._scrub(f"the SPARQL endpoint {self.where} answered what is not SPARQL "
                                         f"results ({ctype or 'no content type'}): {_one_line(e)}")) from None
