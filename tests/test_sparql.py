"""SPARQL: shipped queries on a small task graph, a 3,000-step chain, refusals, errors."""
import csv
import io
import json

import networkx as nx
import pytest

from vrdemo.reasoner.records import Segment
from vrdemo.reasoner.knowledge.sparql import QueryError, check_query, run_query, shipped_queries, shipped_query
from vrdemo.reasoner.taskgraph import build_task_graph, task_graph_to_rdf, write_task_graph

from test_taskgraph import load_demo

D = "https://w3id.org/vrdemo/data/"


@pytest.fixture(scope="module")
def graph():
    segs, snaps, header = load_demo()
    return task_graph_to_rdf(build_task_graph(segs, snaps, header))


@pytest.fixture(scope="module")
def ttl(graph, tmp_path_factory):
    p = tmp_path_factory.mktemp("rdf") / "demo.ttl"
    p.write_text(graph.serialize(format="turtle"))
    return p


def rows(source, query, **kw):
    return list(csv.reader(io.StringIO(run_query(source, query, fmt="csv", **kw))))[1:]


def step(i):
    return D + f"demo/step/{i}"


def test_every_query_is_shipped():
    assert shipped_queries() == ["connectors_joined", "join_durations", "join_goal_spread", "join_goals", "join_orders",
                                 "joins_per_demonstration", "objects_in_order_taken", "steps_before_pin_in_hole",
                                 "steps_depending_on", "time_per_activity"]


def test_objects_in_order_taken(graph):
    assert rows(graph, shipped_query("objects_in_order_taken")) == [["node_1", "0.6", "left"],
                                                                     ["rod_1", "0.8", "right"]]


def test_steps_before_pin_in_hole(ttl):
    # the fixture's one pin-in-hole (step 7) comes right after the two-hand approach
    assert rows(ttl, shipped_query("steps_before_pin_in_hole")) == [[step(7), step(6), "Approach", "both"]]
    # everything it waits for is the path from it
    got = rows(ttl, "SELECT ?step { ?pin vr:dependsOn+ ?step ; vr:index ?i } ORDER BY ?step",
               bindings={"pin": step(7)})
    assert sorted(r[0] for r in got) == sorted(step(i) for i in range(7))


def test_steps_before_pin_in_hole_are_its_direct_dependencies():
    # a simulated truss demonstration (several pins, noisy recognition): the
    # answer is what networkx finds, pin by pin, step by step
    from vrdemo.reasoner.tree import load_model
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.sim.examples import EXAMPLES_DIR
    res = reason(EXAMPLES_DIR / "truss_p1.jsonl.gz", load_model(None, load_rules()))
    G = build_task_graph(res.segments, res.snaps, res.header)
    idx = nx.get_node_attributes(G, "index")
    want = sorted((idx[p], idx[u]) for p, d in G.nodes(data=True) if d["activity"] == "PinInHole"
                  for u in G.predecessors(p) if G.edges[u, p]["depends"])
    got = rows(G, shipped_query("steps_before_pin_in_hole"))
    assert len(want) >= 3
    assert [(r[0], r[1]) for r in got] == [(step(p), step(u)) for p, u in want]
    assert [r[2] for r in got] == [G.nodes[f"s{u}"]["activity"] for _, u in want]


def test_connectors_joined(graph):
    assert rows(graph, shipped_query("connectors_joined")) == [[step(7), "node_1.c0", "rod_1.a", "2.9"]]


def test_time_per_activity(graph):
    got = {r[0]: (int(r[1]), round(float(r[2]), 6)) for r in rows(graph, shipped_query("time_per_activity"))}
    assert got == {"PutSomethingSomewhere": (3, 2.2), "Reach": (2, 1.0), "Take": (2, 0.8),
                   "Approach": (1, 0.4), "PinInHole": (1, 0.4), "Release": (1, 0.4)}


def test_steps_depending_on_needs_its_step_and_finds_dependents(graph):
    q = shipped_query("steps_depending_on")
    with pytest.raises(QueryError, match=r"needs \?step bound"):
        rows(graph, q)
    # the answer is what networkx finds along the depends edges, in step order
    segs, snaps, header = load_demo()
    G = build_task_graph(segs, snaps, header)
    deps = nx.DiGraph([(u, v) for u, v, e in G.edges(data=True) if e["depends"]])
    for n, d in G.nodes(data=True):
        want = sorted((G.nodes[m]["index"] for m in nx.descendants(deps, n)) if n in deps else [])
        got = rows(graph, q, bindings={"step": step(d["index"])})
        assert [r[0] for r in got] == [step(i) for i in want]
        assert [(r[1], r[2]) for r in got] == [(G.nodes[f"s{i}"]["activity"], G.nodes[f"s{i}"]["channel"])
                                               for i in want]
    # any spelling of the IRI binds; a step that is not there has no dependents
    full = rows(graph, q, bindings={"step": step(1)})
    assert full and rows(graph, q, bindings={"step": f"<{step(1)}>"}) == full
    assert rows(graph, q, bindings={"step": "data:demo/step/1"}) == full
    assert rows(graph, q, bindings={"step": "data:demo/no-such-step"}) == []


def test_table_output_aligned_and_shortened(graph):
    out = run_query(graph, shipped_query("connectors_joined"))
    lines = out.splitlines()
    assert lines[0].split() == ["step", "first", "second", "time"]
    assert lines[2].split() == ["data:demo/step/7", "node_1.c0", "rod_1.a", "2.9"]
    assert lines[0].index("first") == lines[2].index("node_1.c0")
    assert lines[-1] == "(1 row)"
    assert run_query(graph, "ASK { ?s a vr:TaskStep }") == "true\n"
    assert json.loads(run_query(graph, "SELECT ?s { ?s vr:activity vr:Take }", fmt="json"))["head"]["vars"] == ["s"]


def test_a_query_may_declare_its_own_prefixes(graph):
    q = "PREFIX v: <https://w3id.org/vrdemo/ontology#>\nSELECT (COUNT(*) AS ?n) { ?s a v:TaskStep }"
    assert rows(graph, q) == [["10"]]


def test_chain_of_3000_steps_no_recursion_error(tmp_path):
    segs = [Segment("right", ["Reach", "Take", "PutSomethingSomewhere", "Release"][k % 4], 10 * k, 10 * k + 9,
                    0.1 * k, 0.1 * k + 0.09) for k in range(3000)]
    p = tmp_path / "chain.ttl"
    write_task_graph(build_task_graph(segs, [], rec_id="chain"), p)
    first, last = f"<{D}chain/step/0>", f"<{D}chain/step/2999>"
    assert rows(p, f"SELECT (COUNT(*) AS ?n) {{ {first} vr:next+ ?b }}") == [["2999"]]
    assert rows(p, f"SELECT (COUNT(*) AS ?n) {{ {last} vr:dependsOn+ ?b }}") == [["2999"]]
    assert run_query(p, r"ASK { data:chain\/step\/0 vr:next+ data:chain\/step\/2999 }") == "true\n"
    assert len(rows(p, shipped_query("steps_depending_on"), bindings={"step": "data:chain/step/0"})) == 2999


@pytest.mark.parametrize("query, word", [
    ("PREFIX ex: <http://example.org/>\n# insert something\nINSERT DATA { ex:a ex:b ex:c }", "INSERT"),
    ("# comment first\nLOAD <http://example.org/data.ttl>", "LOAD"),
    ("DELETE WHERE { ?s ?p ?o }", "DELETE"),
    ("CLEAR ALL", "CLEAR"), ("DROP GRAPH <http://x/>", "DROP"), ("CREATE GRAPH <http://x/>", "CREATE"),
    ("SELECT * WHERE { SERVICE <http://example.org/sparql> { ?s ?p ?o } }", "SERVICE"),
    ("SELECT * WHERE { ?s ?p ?o } ; DROP ALL", "DROP"),
])
def test_updates_and_service_are_refused(graph, query, word):
    with pytest.raises(QueryError, match=f"refused.*{word}") as e:
        run_query(graph, query)
    assert "\n" not in str(e.value)


def test_words_in_strings_iris_comments_and_variables_are_not_refused(graph):
    q = ('# DROP ALL, SERVICE\nSELECT ?service ?drop WHERE { ?service vr:label ?drop . '
         'FILTER(?drop != "INSERT DATA" && ?service != <http://example.org/LOAD>) } LIMIT 1')
    assert len(rows(graph, q)) == 1
    assert check_query("SELECT * { ?s vr:label 'it''s # not a comment' }") == {}


def test_syntax_error_names_its_position(graph):
    with pytest.raises(QueryError, match=r"line 3, column \d+") as e:
        run_query(graph, "SELECT ?s\nWHERE {\n  ?s vr:label ?o . FILTER( }")
    assert "\n" not in str(e.value) and len(str(e.value)) < 200


def test_unknown_prefix_is_one_line(graph):
    with pytest.raises(QueryError, match=r"unknown prefix 'foo:' at line 2, column 6") as e:
        run_query(graph, "SELECT * WHERE {\n  ?s foo:bar ?o }")
    assert "\n" not in str(e.value)


def test_not_rdf_file_names_the_file(tmp_path):
    p = tmp_path / "notes.ttl"
    p.write_text("this is not { turtle at all\n")
    with pytest.raises(QueryError, match="notes.ttl: not RDF") as e:
        run_query(p, "SELECT * { ?s ?p ?o }")
    assert "\n" not in str(e.value)
    with pytest.raises(QueryError, match="no such file"):
        run_query(tmp_path / "missing.nt", "SELECT * { ?s ?p ?o }")
    with pytest.raises(QueryError, match="not an RDF file"):
        run_query(tmp_path / "data.csv", "SELECT * { ?s ?p ?o }")


def test_table_cells_from_tsv_equal_the_terms_themselves():
    # run_query builds table cells from the engine's TSV; they must read as
    # the terms do (IRIs shortened, doubles and decimals as %.10g, escapes decoded)
    import pyoxigraph as ox
    from vrdemo.reasoner.knowledge.results_table import Shortener
    from vrdemo.reasoner.knowledge.sparql import DEFAULT_PREFIXES
    values = ('1 -7 2.5 "3.25e2"^^xsd:double "1e-300"^^xsd:double "-INF"^^xsd:double '
              '"tab\\there \\"q\\" back\\\\slash \\u00e9"  "hi"@en-GB true false <http://a/b#c> '
              '<https://w3id.org/vrdemo/data/demo/step/3> vr:Take "5"^^<http://x/dt> "x"^^xsd:double ""')
    q = f"SELECT ?v {{ {{ VALUES ?v {{ {values} UNDEF }} }} UNION {{ BIND(BNODE() AS ?v) }} }}"
    store = ox.Store()
    expected = [Shortener(DEFAULT_PREFIXES)(sol["v"]) for sol in store.query(q, prefixes=DEFAULT_PREFIXES)]
    got = run_query(store, q).splitlines()[2:-1]
    assert [g.rstrip() for g in got[:-1]] == [e.rstrip() for e in expected[:-1]]
    assert got[-1].startswith("_:") and expected[-1].startswith("_:")      # a fresh blank node each run
    assert "tab\there \"q\" back\\slash é" in expected and "325" in expected and "vr:Take" in expected


def test_a_task_graph_is_queried_as_it_is(graph):
    segs, snaps, header = load_demo()
    G = build_task_graph(segs, snaps, header)
    for name in ("time_per_activity", "connectors_joined", "objects_in_order_taken"):
        assert run_query(G, shipped_query(name)) == run_query(graph, shipped_query(name))


def test_bindings_open_the_pattern_with_values():
    import pyoxigraph as ox
    from vrdemo.reasoner.knowledge.sparql import with_values
    s1, lit = ox.NamedNode("http://x/s1"), ox.Literal("3", datatype=ox.NamedNode("http://www.w3.org/2001/XMLSchema#integer"))
    v = "VALUES (?s) { (<http://x/s1>) }"
    assert with_values("SELECT ?o { ?s ?p ?o }", {"s": s1}) == f"SELECT ?o {{ {v} ?s ?p ?o }}"
    # braces in a comment, a string or before the pattern are not the pattern's
    q = '# { not here\nSELECT ("{" AS ?b) ?o FROM <http://g/> WHERE { ?s ?p ?o }'
    assert with_values(q, {"s": s1}).endswith(f"WHERE {{ {v} ?s ?p ?o }}")
    # CONSTRUCT: after the template; CONSTRUCT WHERE: in its only pattern
    assert with_values("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }", {"s": s1}) == \
        f"CONSTRUCT {{ ?s ?p ?o }} WHERE {{ {v} ?s ?p ?o }}"
    assert with_values("CONSTRUCT WHERE { ?s ?p ?o }", {"s": s1}) == f"CONSTRUCT WHERE {{ {v} ?s ?p ?o }}"
    # a pattern that is only a sub-select is wrapped, so it still parses
    sub = with_values("SELECT * { SELECT ?s { ?s ?p ?o } LIMIT 3 }", {"s": s1, "n": lit})
    assert sub.startswith('SELECT * { VALUES (?s ?n) { (<http://x/s1> "3"^^<http://www.w3.org/2001/XMLSchema#integer>) }')
    ox.Store().query(sub)
    with pytest.raises(QueryError, match="no WHERE pattern"):
        with_values("DESCRIBE <http://x/s1>", {"s": s1})
    with pytest.raises(QueryError, match="blank node"):
        with_values("SELECT * { ?s ?p ?o }", {"s": ox.BlankNode("b0")})
    with pytest.raises(QueryError, match="'a-b': not a variable name"):
        with_values("SELECT * { ?s ?p ?o }", {"a-b": s1})


def test_a_bound_variable_is_seen_by_filters_and_in_every_query_form(graph):
    # bound as if pre-bound: a FILTER of the same group sees it, even where no pattern binds it
    q = "SELECT ?d { ?d vr:dependsOn ?x . FILTER(?x = ?step) } ORDER BY ?d"
    assert [r[0] for r in rows(graph, q, bindings={"step": step(6)})] == [step(7)]
    assert run_query(graph, "ASK { ?step vr:label 'Reach' }", bindings={"step": step(0)}) == "true\n"
    assert run_query(graph, "ASK { ?step vr:label 'Reach' }", bindings={"step": step(2)}) == "false\n"
    nt = run_query(graph, "CONSTRUCT { ?step vr:label ?l } WHERE { ?step vr:label ?l }", bindings={"step": step(0)})
    assert nt == f'<{step(0)}> <https://w3id.org/vrdemo/ontology#label> "Reach" .\n'
    # numbers bind as typed literals, and several variables at once
    q = "SELECT ?s { ?s vr:index ?i ; vr:channel ?c }"
    assert rows(graph, q, bindings={"i": 3, "c": "right"}) == [[step(3)]]


def test_a_syntax_error_is_placed_in_the_query_as_written_when_bound(graph):
    q = "SELECT ?s\nWHERE { ?s vr:label ?o . FILTER( }"
    with pytest.raises(QueryError, match=r"line 2, column (\d+)") as e:
        run_query(graph, q, bindings={"s": step(0)})
    with pytest.raises(QueryError) as e0:
        run_query(graph, q)
    assert str(e.value) == str(e0.value)


@pytest.mark.parametrize("query, expected", [
    # an unbound last column: lines carry no trailing spaces
    ("SELECT ?a ?b { VALUES (?a ?b) { (1 UNDEF) (22 'x') } }",
     "a   b\n--  -\n1\n22  x\n(2 rows)\n"),
    ("SELECT ?a { VALUES ?a { UNDEF } }", "a\n-\n\n(1 row)\n"),
    ("SELECT ?a ?b { FILTER(false) }", "a  b\n-  -\n(0 rows)\n"),
    ("SELECT ?b ?a { VALUES (?a ?b) { (<https://w3id.org/vrdemo/data/x> ' y ') } }",
     "b    a\n---  ------\n y   data:x\n(1 row)\n"),
])
def test_table_layout(query, expected):
    import pyoxigraph as ox
    assert run_query(ox.Store(), query) == expected
