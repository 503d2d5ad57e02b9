"""vrdemo store and vrdemo query over a store: an on-disk Oxigraph store, and a real SPARQL server.

The plans are the shipped demonstrations' (sim/examples), reasoned once here.
The server is Oxigraph's own (``oxigraph serve``, the test extra), started on
loopback for each test that needs one and stopped after it.
"""
import base64
import csv
import http.server
import io
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest

from vrdemo.cli import main
from builders import run_cli as run
from vrdemo.reasoner.knowledge.sparql import run_query, shipped_queries, shipped_query
from vrdemo.reasoner.knowledge.store import (ENV_PASSWORD, ENV_TOKEN, ENV_USER, EndpointStore, LocalStore,
                                             StoreError, demonstration_of, graph_iri, read_rdf_source)

ROOT = Path(__file__).parent.parent
EXAMPLES = ROOT / "sim" / "examples"
#: The two truss demonstrations stored (each joins node_1.c0 to rod_1.a, then node_1.c1 to rod_2.a).
DEMOS = ("truss_p2", "truss_minimal_p2")
#: Cross-demonstration queries (the others ask about one plan).
MERGED = ("joins_per_demonstration", "join_orders", "join_durations", "join_goal_spread")
SECRET = "s3cr3t-Pa55word"


def one_error(code, err, *words):
    assert "Traceback" not in err, err
    assert code == 2 and err.startswith("vrdemo: error: ") and err.count("\n") == 1, (code, err)
    for w in words:
        assert w in err, (w, err)


def rows(text):
    return list(csv.reader(io.StringIO(text)))[1:]


def tree(folder):
    """Every file under ``folder`` with its bytes (what a test checks is left as it was)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(Path(folder).rglob("*")) if p.is_file()}


@pytest.fixture(autouse=True)
def no_credentials(monkeypatch, tmp_path):
    """No credentials from the machine running the tests: none in the environment, no netrc file."""
    for name in (ENV_USER, ENV_PASSWORD, ENV_TOKEN):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("NETRC", str(tmp_path / "no-netrc"))


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """The plans (.nt) of DEMOS, and the facts (.nt) of the first, as vrdemo reason writes them."""
    d = tmp_path_factory.mktemp("plans")
    for i, name in enumerate(DEMOS):
        extra = ["--facts", str(d / f"{name}.facts.nt")] if i == 0 else []
        assert main(["reason", str(EXAMPLES / f"{name}.jsonl.gz"), "--taskgraph", str(d / f"{name}.nt"), "-q",
                     *extra]) == 0
    return d


@pytest.fixture
def plans(made, tmp_path):
    """A copy of the plans and facts in this test's folder."""
    d = tmp_path / "in"
    shutil.copytree(made, d)
    return d


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server(tmp_path):
    """``oxigraph serve`` on a free loopback port, its data in a folder of the test's: (URL, folder, log)."""
    exe = shutil.which("oxigraph")
    if exe is None:
        pytest.skip("the oxigraph command (pip install oxigraph, in the test extra) is not installed")
    port, data, log = _free_port(), tmp_path / "server-data", tmp_path / "server.log"
    url = f"http://127.0.0.1:{port}"
    with open(log, "wb") as out:
        proc = subprocess.Popen([exe, "serve", "--location", str(data), "--bind", f"127.0.0.1:{port}"],
                                stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                urllib.request.urlopen(f"{url}/query?query=ASK%7B%7D", timeout=1).read()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"oxigraph serve did not answer: {log.read_text(errors='replace')[-500:]}")
                time.sleep(0.1)
        yield url, data, log
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


# --------------------------------------------------------------------------- an on-disk store

def test_store_puts_each_demonstration_in_its_graph_and_query_sees_them_all(plans, tmp_path, capsys):
    st = tmp_path / "st"
    code, out, err = run(capsys, "store", *(plans / f"{n}.nt" for n in DEMOS), "--store", st)
    assert code == 0, err
    assert out.splitlines() == [f"{n} -> {graph_iri(n)} ({plans / f'{n}.nt'})" for n in DEMOS]
    assert err == f"stored 2 demonstration(s) in {st}; it holds 2\n"
    with LocalStore.open_read_only(st) as s:
        assert s.demonstrations() == sorted(DEMOS)
        counts = s.triples()
    for n in DEMOS:                               # each graph holds its plan's triples, and only them
        assert counts[graph_iri(n)] == len((plans / f"{n}.nt").read_text().splitlines())
    # over the store, a shipped query answers what it answers over each plan, together
    code, out, _ = run(capsys, "query", "--store", st, "connectors_joined", "--format", "csv")
    assert code == 0
    each = [r for n in DEMOS for r in rows(run_query(plans / f"{n}.nt", shipped_query("connectors_joined"), "csv"))]
    assert sorted(rows(out)) == sorted(each) and len(each) == 4
    # --graph: one demonstration alone
    code, out, _ = run(capsys, "query", "--store", st, "connectors_joined", "--format", "csv", "--graph", DEMOS[0])
    assert code == 0 and rows(out) == rows(run_query(plans / f"{DEMOS[0]}.nt", shipped_query("connectors_joined"),
                                                     "csv"))


def test_storing_a_demonstration_again_replaces_its_graph_never_doubles_it(plans, tmp_path, capsys):
    st = tmp_path / "st"
    assert run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--store", st)[0] == 0
    with LocalStore.open_read_only(st) as s:
        first = s.triples()
    code, out, err = run(capsys, "store", plans / f"{DEMOS[0]}.nt", plans / f"{DEMOS[1]}.nt", "--store", st)
    assert code == 0 and out.splitlines()[0].endswith("; replaced)") and "(1 replaced); it holds 2" in err
    with LocalStore.open_read_only(st) as s:
        assert s.triples()[graph_iri(DEMOS[0])] == first[graph_iri(DEMOS[0])] and len(s.graphs()) == 2
    code, out, _ = run(capsys, "query", "--store", st, "SELECT (COUNT(*) AS ?n) { ?s ?p ?o }", "--format", "csv")
    lines = sum(len((plans / f"{n}.nt").read_text().splitlines()) for n in DEMOS)
    assert rows(out) == [[str(lines)]]


def test_a_recording_is_reasoned_and_its_plan_stored_as_its_file_would_be(plans, tmp_path, capsys):
    rec, st = EXAMPLES / f"{DEMOS[1]}.jsonl.gz", tmp_path / "st"
    code, out, err = run(capsys, "store", rec, "--store", st)
    assert code == 0 and out == f"{DEMOS[1]} -> {graph_iri(DEMOS[1])} ({rec})\n" and "frames labelled" in err
    q = "CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }"
    from_store = run_query(LocalStore.open_read_only(st), q)
    assert sorted(from_store.splitlines()) == sorted(run_query(plans / f"{DEMOS[1]}.nt", q).splitlines())


def test_facts_and_plan_of_one_demonstration_share_its_graph(plans, tmp_path, capsys):
    name, st = DEMOS[0], tmp_path / "st"
    facts = read_rdf_source(plans / f"{name}.facts.nt")
    assert facts.demonstration == name and facts.kinds == {"facts"}
    assert read_rdf_source(plans / f"{name}.nt").kinds == {"plan"}
    code, out, _ = run(capsys, "store", plans / f"{name}.facts.nt", plans / f"{name}.nt", "--store", st)
    assert code == 0 and out.count("\n") == 1
    with LocalStore.open_read_only(st) as s:
        assert s.graphs() == [graph_iri(name)]
        assert s.triples()[graph_iri(name)] >= len(facts.ntriples.splitlines())
    # the same plan twice under two names is two plans of one demonstration: refused
    shutil.copy(plans / f"{name}.nt", tmp_path / "again.nt")
    code, out, err = run(capsys, "store", plans / f"{name}.nt", tmp_path / "again.nt", "--store", tmp_path / "other")
    one_error(code, err, "again.nt", name, "plan")
    assert not (tmp_path / "other").exists()


def test_every_shipped_query_runs_over_a_store_and_over_one_plan(plans, tmp_path, capsys):
    st = tmp_path / "st"
    assert run(capsys, "store", plans, "--store", st, "-q")[0] == 0        # a folder: its plans and facts
    assert set(MERGED) <= set(shipped_queries())
    for name in shipped_queries():
        bind = ["--bind", f"step=data:{DEMOS[0]}/step/3"] if name == "steps_depending_on" else []
        code, out, err = run(capsys, "query", "--store", st, name, *bind)
        assert code == 0 and re.search(r"^\((\d+ rows|1 row)\)$", out, re.M), (name, err)
        code, out, err = run(capsys, "query", plans / f"{DEMOS[0]}.nt", name, *bind)
        assert code == 0 and err == "", (name, err)


def test_the_merged_queries_answer_across_demonstrations(plans, tmp_path, capsys):
    st = tmp_path / "st"
    assert run(capsys, "store", *(plans / f"{n}.nt" for n in DEMOS), "--store", st)[0] == 0

    def ask(name, *more):
        code, out, err = run(capsys, "query", "--store", st, name, "--format", "csv", *more)
        assert code == 0, err
        return rows(out)
    joins = ask("joins_per_demonstration")
    assert [(d, o, a, b) for d, o, a, b, _, _ in joins] == [
        (d, o, a, b) for d in sorted(DEMOS) for o, a, b in (("1", "node_1.c0", "rod_1.a"), ("2", "node_1.c1", "rod_2.a"))]
    assert ask("join_orders") == [["node_1.c0+rod_1.a", "node_1.c1+rod_2.a", "2"]]
    # the durations: the join steps' own, as each plan gives them
    each = {}
    for n in DEMOS:
        for step, first, second, _ in rows(run_query(plans / f"{n}.nt", shipped_query("connectors_joined"), "csv")):
            d = rows(run_query(plans / f"{n}.nt", f"SELECT ?d {{ <{step}> vr:duration ?d }}", "csv"))[0][0]
            each.setdefault((first, second), []).append(float(d))
    got = {(a, b): (int(n), float(lo), float(mean), float(hi)) for a, b, n, lo, mean, hi in ask("join_durations")}
    assert got.keys() == each.keys()
    for k, ds in each.items():
        assert got[k][0] == 2 and got[k][1:] == pytest.approx((min(ds), sum(ds) / 2, max(ds)))
    spread = ask("join_goal_spread")
    assert [(m, r, n) for m, r, n, *_ in spread] == [("rod_1.a", "node_1.c0", "2"), ("rod_2.a", "node_1.c1", "2")]
    for row in spread:                            # one truss, one goal: the snaps agree to a fraction of a mm
        assert all(0 <= float(v) < 1e-3 for v in row[6:]), row
    assert ask("join_durations", "--graph", DEMOS[1])[0][2] == "1"


def test_a_store_folder_is_refused_in_one_line_when_unusable(plans, tmp_path, capsys):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    before = tree(tmp_path)
    for where, words in ((tmp_path / "mine", ["holds other files"]), (tmp_path / "none" / "st", ["does not exist"]),
                         (plans / f"{DEMOS[0]}.nt", ["is a file"])):
        code, out, err = run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--store", where)
        one_error(code, err, str(where), *words)
        assert out == "" and tree(tmp_path) == before
    code, out, err = run(capsys, "query", "--store", tmp_path / "mine", "connectors_joined")
    one_error(code, err, "no store here", "vrdemo store")


_HOLD = """
import sys, time
from vrdemo.reasoner.knowledge.store import LocalStore
s = LocalStore(sys.argv[1])
print("open", flush=True)
sys.stdin.readline()
"""


def test_a_store_another_process_has_open_is_said_in_one_line(plans, tmp_path, capsys):
    st = tmp_path / "st"
    assert run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--store", st)[0] == 0
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(st)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline() == "open\n"
        before = tree(plans)
        code, out, err = run(capsys, "store", plans / f"{DEMOS[1]}.nt", "--store", st)
        one_error(code, err, str(st), "in use by another process")
        assert out == "" and tree(plans) == before
        code, out, _ = run(capsys, "query", "--store", st, "connectors_joined", "--format", "csv")
        assert code == 0 and len(rows(out)) == 2      # queries read it meanwhile: the first demonstration only
    finally:
        holder.communicate("\n", timeout=30)
    assert run(capsys, "store", plans / f"{DEMOS[1]}.nt", "--store", st)[0] == 0      # free again


@pytest.fixture
def unwritable(tmp_path):
    """A folder nobody may write in: read-only for a user, immutable (chattr +i) for root."""
    d = tmp_path / "locked"
    d.mkdir()
    if os.geteuid() == 0:
        if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(d)]).returncode != 0:
            pytest.skip("running as root, where file modes do not bind, and chattr +i is not available here")
        yield d
        subprocess.run(["chattr", "-i", str(d)], check=True)
    else:
        d.chmod(0o555)
        yield d
        d.chmod(0o755)


def test_a_folder_that_cannot_be_written_is_said_in_one_line(plans, unwritable, capsys):
    for where in (unwritable, unwritable / "st"):
        code, out, err = run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--store", where)
        one_error(code, err, str(where), "cannot write the store here")
    assert list(unwritable.iterdir()) == []


# --------------------------------------------------------------------------- a SPARQL server

def test_an_endpoint_stores_and_answers_as_the_local_store_does(plans, tmp_path, server, capsys):
    url, _, _ = server
    files = [plans / f"{n}.nt" for n in DEMOS]
    code, out, err = run(capsys, "store", *files, "--endpoint", url)
    assert code == 0 and out.count("\n") == 2 and f"in {url}; it holds 2" in err
    assert run(capsys, "store", files[0], "--endpoint", url)[1].endswith("; replaced)\n")
    assert run(capsys, "store", *files, "--store", tmp_path / "st", "-q")[0] == 0
    for name in ("connectors_joined", *MERGED):
        served = run(capsys, "query", "--endpoint", url, name, "--format", "csv")
        local = run(capsys, "query", "--store", tmp_path / "st", name, "--format", "csv")
        assert served[0] == 0 and served[1] == local[1], name
    count = "SELECT (COUNT(*) AS ?n) { ?s ?p ?o }"
    code, out, _ = run(capsys, "query", "--endpoint", url, count, "--format", "csv")
    assert rows(out) == [[str(sum(len(f.read_text().splitlines()) for f in files))]]      # replaced, not doubled
    code, out, _ = run(capsys, "query", "--endpoint", url, count, "--format", "csv", "--graph", DEMOS[1])
    assert rows(out) == [[str(len(files[1].read_text().splitlines()))]]
    assert EndpointStore(url).demonstrations() == sorted(DEMOS)


def test_an_endpoint_that_is_down_is_one_line_and_the_files_are_kept(plans, tmp_path, capsys):
    url = f"http://127.0.0.1:{_free_port()}"                   # nothing listens there
    before = tree(tmp_path)
    for argv in (["store", plans / f"{DEMOS[0]}.nt", "--endpoint", url], ["query", "--endpoint", url, "join_orders"]):
        code, out, err = run(capsys, *argv)
        one_error(code, err, url, "connection refused", "start the server")
        assert out == "" and tree(tmp_path) == before


class _Recorder(http.server.BaseHTTPRequestHandler):
    """A server that refuses every request (HTTP ``status``) and keeps each request's headers."""

    status, seen = 401, []

    def _refuse(self):
        type(self).seen.append(dict(self.headers))
        body = b"Unauthorized\n"
        self.send_response(self.status)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    do_GET = do_POST = do_PUT = _refuse

    def log_message(self, *a):
        pass


@pytest.fixture
def refusing():
    _Recorder.seen = []
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Recorder)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


def test_an_endpoint_refusing_is_one_line_saying_where_credentials_come_from(plans, tmp_path, refusing, capsys,
                                                                               monkeypatch):
    code, out, err = run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--endpoint", refusing)
    one_error(code, err, refusing, "needs credentials (HTTP 401)", ENV_USER, "netrc")
    assert "Authorization" not in _Recorder.seen[-1]
    monkeypatch.setenv(ENV_USER, "lab")
    monkeypatch.setenv(ENV_PASSWORD, SECRET)
    code, out, err = run(capsys, "query", "--endpoint", refusing, "join_orders", "-v")
    one_error(code, err, "refused the credentials given (HTTP 401)")
    assert SECRET not in out + err
    sent = _Recorder.seen[-1]["Authorization"]     # the credentials went to the server, in the header only
    assert base64.b64decode(sent.split()[1]).decode() == f"lab:{SECRET}"


def test_credentials_come_from_a_netrc_file_by_host(plans, tmp_path, refusing, capsys, monkeypatch):
    netrc = tmp_path / "netrc"
    netrc.write_text(f"machine 127.0.0.1 login lab password {SECRET}\n")
    netrc.chmod(0o600)
    monkeypatch.setenv("NETRC", str(netrc))
    code, out, err = run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--endpoint", refusing)
    one_error(code, err, "refused the credentials given")
    assert SECRET not in out + err
    assert base64.b64decode(_Recorder.seen[-1]["Authorization"].split()[1]).decode() == f"lab:{SECRET}"
    monkeypatch.setenv(ENV_TOKEN, SECRET)                     # the environment first
    run(capsys, "store", plans / f"{DEMOS[0]}.nt", "--endpoint", refusing)
    assert _Recorder.seen[-1]["Authorization"] == f"Bearer {SECRET}"


def test_credentials_in_the_address_are_refused_and_never_shown(plans, tmp_path, capsys):
    before = tree(tmp_path)
    for argv in (["store", plans / f"{DEMOS[0]}.nt"], ["query", "join_orders"]):
        code, out, err = run(capsys, *argv, "--endpoint", f"http://lab:{SECRET}@127.0.0.1:9")
        one_error(code, err, "--endpoint http://127.0.0.1:9", "credentials in the address are refused", ENV_USER)
        assert SECRET not in out + err and "lab" not in err
    assert tree(tmp_path) == before


def test_credentials_never_appear_in_output_logs_or_stored_graphs(plans, tmp_path, server, capsys, monkeypatch):
    url, data, log = server
    monkeypatch.setenv(ENV_USER, "lab")
    monkeypatch.setenv(ENV_PASSWORD, SECRET)
    said = []
    for argv in (["store", *(plans / f"{n}.nt" for n in DEMOS), "--endpoint", url, "-v"],
                 ["query", "--endpoint", url, "join_durations", "-v"],
                 ["query", "--endpoint", url, "CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }", "-v"],
                 ["query", "--endpoint", url, "--query-path", "nowhere", "join_orders"]):
        code, out, err = run(capsys, *argv)
        said.append(out + err)
        assert code in (0, 2), err
    assert "triples" not in said[2] and "rod_1.a" in said[2]          # every stored triple, read back
    basic = base64.b64encode(f"lab:{SECRET}".encode()).decode()
    for text in said:
        assert SECRET not in text and basic not in text
    stored = b"".join(tree(data).values()) + log.read_bytes()
    assert SECRET.encode() not in stored and basic.encode() not in stored


# --------------------------------------------------------------------------- the library's boundaries

def test_graph_names_read_back():
    for name in ("truss_p1", "rod test", "ä/b"):
        assert demonstration_of(graph_iri(name)) == name
    assert demonstration_of("http://example.org/g") is None


def test_a_plan_json_or_a_file_of_no_demonstration_is_refused_by_name(tmp_path):
    (tmp_path / "plan.json").write_text("{}")
    (tmp_path / "other.ttl").write_text("<urn:x:a> <urn:x:b> <urn:x:c> .\n")
    with pytest.raises(StoreError, match=r"plan\.json: a plan's JSON is not RDF; give the plan as \.ttl or \.nt"):
        read_rdf_source(tmp_path / "plan.json")
    with pytest.raises(StoreError, match=r"other\.ttl: names no demonstration"):
        read_rdf_source(tmp_path / "other.ttl")


def test_sparql_and_the_store_import_nothing_of_the_task_graph():
    code = ("import sys; import vrdemo.reasoner.knowledge.sparql, vrdemo.reasoner.knowledge.store; "
            "print(sorted(m for m in sys.modules if m.startswith('vrdemo.reasoner.taskgraph')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stderr
