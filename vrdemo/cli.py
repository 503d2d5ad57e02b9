"""The ``vrdemo`` command: reason over recordings, evaluate, train, check, query, simulate.

Each subcommand is a function ``cmd_<name>(args) -> int`` that checks its
options, calls the library and prints; :func:`main` parses and turns the
project's errors (:class:`~vrdemo.reasoner.errors.VrdemoError`) into one
line on stderr and exit status 2. What the commands share is in
:mod:`vrdemo.options`.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import sys
import time
from pathlib import Path

from vrdemo.options import (SEED, STDOUT, HostPort, Integer, Parser, Progress, ProgressLine, Speed, SubParser,
                            UsageError,
                            fewer_collections,
                            add_command, check_output, detail, expand_recordings, one_to_stdout, output_file,
                            quiet, read_text, say, verbose, want_progress)
from vrdemo.reasoner.errors import VrdemoError

__all__ = ["main", "build_parser", "UsageError"]

EXIT_OK, EXIT_DIFFER, EXIT_BAD_INPUT = 0, 1, 2
#: What --taskgraph and taskgraph -o write (reasoner.taskgraph.FORMATS, not imported at start-up).
TASKGRAPH_FORMATS = (".ttl", ".nt", ".graphml", ".dot", ".json", ".xml", ".png")
#: Modules the simulator's commands need that the reasoner does not, and how to get them.
SIMULATOR_MODULES = {"pybullet": "pybullet", "pybullet_data": "pybullet", "pybullet_utils": "pybullet"}


def _rules(args):
    from vrdemo.reasoner.rules import load_rules
    return load_rules(args.rules or ())


def _model(args, extend: bool = False):
    """The model (``--model`` or the packaged one) with the rules; ``extend``: relearnt for the
    rules' activities it does not label, said on stderr."""
    from vrdemo.reasoner.tree import extend_model, load_model
    model = load_model(getattr(args, "model", None), _rules(args))
    if not extend:
        return model
    model, missed = extend_model(model)
    if missed:
        say(args, f"note: {_model_name(args)} does not label {', '.join(missed)} as the rules define; "
                  f"its trees are relearnt with the rules' patterns for this run "
                  f"(to keep such a model: {_train_hint(args)})")
    return model


def _model_name(args) -> str:
    return getattr(args, "model", None) or "the packaged model"


def _train_hint(args) -> str:
    rules = " ".join(f"--rules {d}" for d in (args.rules or ())) or "--rules DIR"
    return f"vrdemo train RECORDINGS {rules} -o MODEL.json"


def example_path(name: str = "truss_p1") -> Path:
    from vrdemo.sim.examples import example_path as find
    return find(name)


def _reason_one(args, model, path, **outputs):
    from vrdemo.reasoner.pipeline import reason
    prog = Progress(Path(str(path)).name, want_progress(args))
    started = time.perf_counter()
    try:
        res = reason(path, model, allow_truncated=args.allow_truncated,
                     skip_bad_frames=args.skip_bad_frames, min_frames=args.min_frames,
                     progress=prog, **outputs)
    finally:
        prog.done()
    seconds = time.perf_counter() - started
    detail(args, f"{Path(str(path)).name}: read and reasoned in {seconds:.2f} s "
                 f"({res.frames / max(seconds, 1e-9):,.0f} frames/s, {len(res.segments)} segments)")
    return res


def _report(args, res) -> None:
    """What was read of a recording (frames, skipped lines, truncation), unless --quiet."""
    from vrdemo.reasoner.report import report_lines
    say(args, *report_lines(res))


def _wrote(args, *paths) -> None:
    detail(args, *(f"wrote {p}" for p in paths if p and p != STDOUT))


#: reason's outputs: option, attribute, what a name must end in, what - (standard output) writes.
REASON_OUTPUTS = (("--frames", "frames", (".csv",), ".csv"), ("--segments", "segments", (".json",), ".json"),
                  ("--facts", "facts", (".ttl", ".nt"), ".nt"), ("--taskgraph", "taskgraph", TASKGRAPH_FORMATS, ".json"),
                  ("--png", "png", (".png",), None))


def cmd_reason(args) -> int:
    paths = expand_recordings(args.recording) if args.recording else []
    if args.out is not None and not paths and args.example:
        paths = [str(example_path(args.example))]
    if paths and (args.out is not None or len(paths) > 1):      # many, or their outputs in a folder
        from vrdemo.batch import reason_many
        return reason_many(args, paths, lambda: _model(args, extend=True), REASON_OUTPUTS)
    args.recording = paths[0] if paths else None
    if args.recording is None and not args.example:
        raise UsageError("give a recording (or --example NAME for a built-in one)")
    alone = [opt for opt, attr, _, _ in REASON_OUTPUTS if getattr(args, attr) == ""]
    if alone:
        raise UsageError(f"{alone[0]}: give a file name ({alone[0]} alone is for --out DIR, which names the "
                         f"files after the recordings)")
    path = args.recording or example_path(args.example)
    for opt, attr, exts, text in REASON_OUTPUTS:
        check_output(getattr(args, attr), exts, opt, stdout=text is not None)
    to_stdout = one_to_stdout(**{opt: getattr(args, attr) for opt, attr, _, _ in REASON_OUTPUTS})
    model = _model(args, extend=True)
    from vrdemo.reasoner.report import segments_document, timeline_table, write_json
    with contextlib.ExitStack() as outputs:       # every output appears at the end, or none does
        tmp = {attr: outputs.enter_context(output_file(getattr(args, attr), text or ".png"))
               if getattr(args, attr) else None for _, attr, _, text in REASON_OUTPUTS}
        res = _reason_one(args, model, path, frames_csv=tmp["frames"], facts=tmp["facts"])
        _report(args, res)
        if to_stdout is None:                     # else standard output is the document asked for
            print(timeline_table(res))
        if args.segments:
            write_json(tmp["segments"], segments_document(res, path))      # tmp: renamed at the end
        if args.taskgraph:
            from vrdemo.reasoner.taskgraph import plan_warnings, task_graph_from_results, write_task_graph
            G = task_graph_from_results([res], model.rules)
            write_task_graph(G, tmp["taskgraph"], model.rules)
            say(args, *plan_warnings(G))
        if args.png:
            from vrdemo.reasoner.plots import plot_result_timeline
            plot_result_timeline(res, tmp["png"], model.rules)
    _wrote(args, *(getattr(args, attr) for _, attr, _, _ in REASON_OUTPUTS))
    return EXIT_OK


def cmd_evaluate(args) -> int:
    from vrdemo.reasoner.evaluate import evaluate_recordings
    if args.png == STDOUT:
        raise UsageError("--png -: pictures cannot go to standard output; give a file name prefix")
    if args.png:
        check_output(str(Path(args.png).with_suffix(".png")), [".png"], "--png")
    model = _model(args, extend=True)
    paths, status = expand_recordings(args.recordings), EXIT_OK
    if len(paths) > 1:                            # in parallel (vrdemo.batch), scored in the order given
        from vrdemo.batch import evaluate_many
        ev, status = evaluate_many(args, paths, model)
        if ev is None:
            return status
    else:
        ev = evaluate_recordings(paths, lambda p: _reason_one(args, model, p), model.rules,
                                 on_result=lambda res: _report(args, res), tolerance=args.tolerance)
    print(json.dumps(ev.report.to_dict(), indent=1) if args.json else ev.report.to_text())
    if args.png:
        from vrdemo.reasoner.plots import plot_evaluation
        conf, timeline = plot_evaluation(ev, args.png, model.rules)
        say(args, f"wrote {conf} and {timeline}")
    return status


def cmd_train(args) -> int:
    check_output(args.output, [".json"], "-o", stdout=True)
    started = time.perf_counter()
    from vrdemo.reasoner.tree import train_from_recordings, train_from_table
    rules = _rules(args)
    status = EXIT_OK
    tables = [p for p in args.inputs if p.lower().endswith((".csv", ".arff", ".csv.gz", ".arff.gz"))]
    recs = [p for p in args.inputs if p not in tables]
    if tables:
        if recs:
            raise UsageError("give either recordings or tables (CSV/ARFF), not both")
        if len(tables) != 1:
            raise UsageError("give one table (CSV or ARFF)")
        result = train_from_table(tables[0], rules, algorithm=args.algorithm,
                                  class_column=args.class_column)
    elif len(expand_recordings(recs)) > 1:        # each one's samples in parallel, learnt once
        from vrdemo.batch import train_many
        result, status = train_many(args, expand_recordings(recs), rules,
                                    info={"recordings": [str(p) for p in recs]})
        if result is None:
            return status
    else:
        result = train_from_recordings(
            expand_recordings(recs), rules, algorithm=args.algorithm,
            no_activity=args.learn_no_activity, allow_truncated=args.allow_truncated,
            skip_bad_frames=args.skip_bad_frames, info={"recordings": [str(p) for p in recs]})
    if result.new_activities:
        say(args, f"warning: truth names activities the rules do not define: "
                  f"{', '.join(result.new_activities)}; they are learnt as classes of their own")
    with output_file(args.output, ".json") as tmp:
        result.save(tmp)
    if args.output != STDOUT:                     # else standard output is the model's JSON
        print(result.model.to_text())
        where = args.output
    else:
        where = "the model's JSON to standard output"
    if not tables:
        say(args, f"wrote {where} ({result.frames:,} frames, {args.algorithm})")
    detail(args, f"trained in {time.perf_counter() - started:.1f} s")
    return status


def _need_c45(model, what):
    if model.algorithm != "c45":
        raise UsageError(f"{what} needs a C4.5 model (this one is {model.algorithm})")


def cmd_tree(args) -> int:
    if args.model and args.model[0] == "show":
        args.model = args.model[1:]
    if len(args.model) > 1:
        raise UsageError("give at most one model file")
    args.model = args.model[0] if args.model else None
    check_output(args.dot, [".dot", ".gv"], "--dot", stdout=True)
    if args.dot == STDOUT and args.swrl:
        raise UsageError("--dot - and --swrl both print on standard output; give --dot a file name")
    model = _model(args)
    detail(args, f"model: {_model_name(args)} ({model.algorithm})")
    if args.dot:
        with output_file(args.dot, ".dot") as tmp:
            Path(tmp).write_text(model.to_dot(), encoding="utf-8")
        _wrote(args, args.dot)
        if args.dot == STDOUT:
            return EXIT_OK
    if args.swrl:
        _need_c45(model, "--swrl")
        from vrdemo.reasoner.knowledge.ontology_gen import tree_to_swrl
        for scope, tree in model.trees.items():
            if tree is not None:
                for rule in tree_to_swrl(tree, scope, model.rules):
                    print(rule)
        return EXIT_OK
    print(model.to_text())
    return EXIT_OK


def cmd_check(args) -> int:
    from vrdemo.reasoner.knowledge.crosscheck import run_crosscheck
    from vrdemo.reasoner.tree import extend_model
    model = _model(args)
    _need_c45(model, "vrdemo check")
    _, missed = extend_model(model)               # the rules' activities the model does not label so
    say(args, "classifying the attribute space with the tree, HermiT (OWL) and Pellet (SWRL) ...")
    started = time.perf_counter()
    result = run_crosscheck(model.trees, model.rules, tolerate=args.tolerate)
    say(args, f"done in {time.perf_counter() - started:.1f} s")
    detail(args, *(f"{k}: {v:.1f} s" for k, v in result.timings.items()))
    print(json.dumps(result.to_dict(), indent=1) if args.json else result.to_text())
    if missed:                                    # the check fails on them: say what to do
        rules = " ".join(f"--rules {d}" for d in (args.rules or ())) or "--rules DIR"
        say(args, f"note: {_model_name(args)} does not label {', '.join(missed)} as the rules define, so the "
                  f"check fails there: train a model with these rules first ({_train_hint(args)}), "
                  f"then vrdemo check {rules} --model MODEL.json")
    return EXIT_OK if result.ok else EXIT_DIFFER


def _open_store(args, *, writing: bool):
    """The store ``--store DIR`` or ``--endpoint URL`` names (``None``: neither); ``writing``: checked,
    not yet opened (:func:`cmd_store` opens it once its sources are read)."""
    from vrdemo.reasoner.knowledge.store import EndpointStore, LocalStore, check_store_folder
    if args.store is not None and args.endpoint is not None:
        raise UsageError("give --store DIR or --endpoint URL, not both")
    if args.endpoint is not None:
        paths = {k: v for k, v in (("query_path", args.query_path), ("store_path", getattr(args, "store_path", None)))
                 if v is not None}
        return EndpointStore(args.endpoint, **paths)
    if args.query_path is not None or getattr(args, "store_path", None) is not None:
        raise UsageError("--query-path and --store-path are a SPARQL endpoint's; give them with --endpoint URL")
    if args.store is None:
        return None
    if writing:
        check_store_folder(args.store)
        return args.store
    return LocalStore.open_read_only(args.store)


def _query_text(args, query) -> str:
    if args.query_file:
        return read_text(args.query_file)
    if query is not None and query.endswith(".rq"):
        return read_text(query)
    if query is not None:
        if re.fullmatch(r"[A-Za-z0-9_\-]+", query.strip()):     # one word: a shipped query's name
            from vrdemo.reasoner.knowledge.sparql import shipped_query
            return shipped_query(query.strip())
        return query
    raise UsageError("give a query, a shipped query's name, or --query-file")


def cmd_query(args) -> int:
    from vrdemo.reasoner.knowledge.sparql import run_query
    store = _open_store(args, writing=False)
    if store is not None:                         # the store is the source: the one word given is the query
        if args.query is not None:
            raise UsageError(f"{args.source}: with --store or --endpoint give only the query (the store is "
                             f"what it runs over)")
        source, query = store, _query_text(args, args.source)
    elif args.source is None:
        raise UsageError("give an RDF file or a recording to query, or --store DIR or --endpoint URL")
    else:
        if args.graph is not None:
            raise UsageError(f"--graph {args.graph}: a demonstration of a store; give --store DIR or --endpoint URL")
        source, query = args.source, _query_text(args, args.query)
    graph = None
    if store is not None and args.graph is not None:
        from vrdemo.reasoner.knowledge.store import graph_iri
        stored = store.demonstrations()
        if args.graph not in stored:
            shown = ", ".join(stored[:5]) + (", ..." if len(stored) > 5 else "") if stored else "none"
            raise UsageError(f"--graph {args.graph}: no such demonstration in {store.where} (stored: {shown})")
        graph = graph_iri(args.graph)
    if isinstance(source, str) and source.endswith((".jsonl", ".jsonl.gz")):
        from vrdemo.reasoner.taskgraph import task_graph_from_results
        model = _model(args, extend=True)
        source = task_graph_from_results([_reason_one(args, model, source)], model.rules)
    bindings = None
    if args.bind:
        bad = [b for b in args.bind if "=" not in b or not b.split("=", 1)[0].lstrip("?$")]
        if bad:
            raise UsageError(f"--bind {bad[0]}: write VAR=VALUE (e.g. --bind step=data:demo/step/3)")
        bindings = dict(b.split("=", 1) for b in args.bind)
    started = time.perf_counter()
    try:
        print(run_query(source, query, fmt=args.format, bindings=bindings, graph=graph), end="")
    finally:
        if store is not None:
            store.close()
    detail(args, f"query ran in {time.perf_counter() - started:.2f} s")
    return EXIT_OK


#: What vrdemo store reads besides recordings (reasoner.knowledge.store.RDF_FORMATS, not imported at start-up).
STORE_RDF = (".ttl", ".nt", ".n3", ".rdf", ".owl", ".jsonld")


def cmd_store(args) -> int:
    """Facts, plans and recordings into a store: one named graph a demonstration, replaced when stored again."""
    from vrdemo.options import RECORDING_ENDINGS, expand_inputs
    from vrdemo.reasoner.knowledge.store import (LocalStore, RdfSource, gather_sources, graph_iri,
                                                 read_rdf_source, store_demonstrations)
    target = _open_store(args, writing=True)
    if target is None:
        raise UsageError("give where to store: --store DIR (an on-disk store, made if missing) or "
                         "--endpoint URL (a SPARQL server)")
    if not isinstance(target, str):
        target.ping()                             # down or refusing: said before any work
    paths = list(dict.fromkeys(expand_inputs(args.sources, STORE_RDF + RECORDING_ENDINGS,
                                             f"RDF file ({', '.join(STORE_RDF)}) or recording (.jsonl, .jsonl.gz)",
                                             "RDF files or recordings")))   # a file named twice is read once
    model = None
    sources = []
    for path in paths:
        if path.lower().endswith(RECORDING_ENDINGS):          # reasoned here: its plan is stored
            from vrdemo.reasoner.taskgraph import task_graph_from_results, task_graph_rdf_text
            model = model or _model(args, extend=True)
            res = _reason_one(args, model, path)
            _report(args, res)
            G = task_graph_from_results([res], model.rules)
            src = RdfSource(G.graph["rec_id"], frozenset({"plan"}), task_graph_rdf_text(G, fmt="nt").encode())
        else:
            src = read_rdf_source(path)
        sources.append((path, src))
    graphs = gather_sources(sources)               # every source read and checked before anything is written
    with (target if not isinstance(target, str) else LocalStore(target)) as store:
        done, held = store_demonstrations(store, graphs)
    for d in done:
        print(f"{d.demonstration} -> {graph_iri(d.demonstration)} ({', '.join(d.sources)}"
              f"{'; replaced' if d.replaced else ''})")
    replaced = sum(d.replaced for d in done)
    say(args, f"stored {len(done)} demonstration(s) in {store.where}"
              f"{f' ({replaced} replaced)' if replaced else ''}; it holds {held}")
    return EXIT_OK


def cmd_taskgraph(args) -> int:
    """One task graph from several demonstrations of the same task."""
    from vrdemo.reasoner.taskgraph import plan_warnings, task_graph_from_results, write_task_graph
    check_output(args.output, TASKGRAPH_FORMATS, "-o", stdout=True)
    model = _model(args, extend=True)
    results, paths, status = [], expand_recordings(args.recordings), EXIT_OK
    if len(paths) > 1:                            # in parallel (vrdemo.batch), merged in the order given
        from vrdemo.batch import taskgraph_many
        results, status = taskgraph_many(args, paths, model)
        if not results:
            return status
    else:
        for path in paths:
            res = _reason_one(args, model, path)
            _report(args, res)
            results.append(res)
    G = task_graph_from_results(results, model.rules)
    with output_file(args.output, ".json") as tmp:        # -: the plan's JSON on standard output
        write_task_graph(G, tmp, model.rules)
    say(args, *plan_warnings(G))
    summary = (f"{G.number_of_nodes()} steps, {G.number_of_edges()} order/dependency edges "
               f"from {len(results)} demonstration(s)")
    if args.output == STDOUT:
        say(args, summary)
    else:
        print(f"{summary} -> {args.output}")
    return status


def cmd_demo(args) -> int:
    """The main job on a fresh simulated demonstration (:func:`vrdemo.demo.run_demo`)."""
    from vrdemo.demo import run_demo
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"{args.out}: --out must be a folder")
    if not Path(args.out).resolve().parent.is_dir():
        raise UsageError(f"{args.out}: folder {Path(args.out).resolve().parent} does not exist")
    from vrdemo.sim.commands import check_scene
    check_scene(args.scene)
    import vrdemo.sim.physics.engine  # noqa: F401 - the simulator: missing, it is said before a folder is made
    started = time.perf_counter()

    def stage(line):                              # the stages as they happen: progress, left out with --quiet
        if not quiet(args):
            print(f"[{time.perf_counter() - started:6.1f} s] {line}" if verbose(args) else line, flush=True)

    report = run_demo(args.out, scene=args.scene, person=args.person, seed=args.seed,
                      robot_seed=args.robot_seed, rules=_rules(args),
                      model=_model(args, extend=True) if args.model or args.rules else None,
                      say=stage)
    print()
    print(report.execution.to_text())
    print(f"\nwrote {', '.join(report.written)} to {args.out}/ in {report.seconds:.0f} s")
    print("robot: " + ("succeeded: it built the person's assembly" if report.robot_succeeded
                       else "FAILED: " + (report.execution.failure or "the assembly differs from the person's")))
    return EXIT_OK if report.robot_succeeded else EXIT_DIFFER


def cmd_import(args) -> int:
    """A ROS bag as a recording (:mod:`vrdemo.interop.bags`); the map file names its frames and topics."""
    if not args.output.endswith((".jsonl", ".jsonl.gz")):
        raise UsageError(f"{args.output}: -o must end in .jsonl or .jsonl.gz")
    check_output(args.output, [".jsonl", ".gz"], "-o")
    from vrdemo.interop.bags import import_bag
    from vrdemo.interop.rig import load_rig
    rig = load_rig(args.map)
    line = ProgressLine() if want_progress(args) else None
    name = Path(args.bag).name
    started = time.perf_counter()
    try:
        imported = import_bag(args.bag, rig, args.output,
                              progress=(lambda n: line.show(f"{name}: {n:,} messages")) if line else None)
    finally:
        if line is not None:
            line.done()
    detail(args, f"{name}: read {imported.messages:,} messages, wrote {imported.frames:,} frames in "
                 f"{time.perf_counter() - started:.1f} s")
    print(f"{imported.frames:,} frames ({imported.duration:.2f} s at {rig.rate_hz:g} Hz, "
          f"{len(rig.hands)} hand{'s' if len(rig.hands) > 1 else ''}, {len(rig.parts)} "
          f"part{'' if len(rig.parts) == 1 else 's'}) -> {args.output}")
    return EXIT_OK


def cmd_export(args) -> int:
    """A recording and what was recognised in it, for Rerun's viewer and Foxglove (:mod:`vrdemo.interop.export`)."""
    if not (args.rerun or args.mcap):
        raise UsageError("export: nothing to do; give --rerun OUT.rrd, --mcap OUT.mcap or both")
    check_output(args.rerun, [".rrd"], "--rerun")
    check_output(args.mcap, [".mcap"], "--mcap")
    model = _model(args, extend=True)
    res = _reason_one(args, model, args.recording)
    _report(args, res)
    from vrdemo.interop.export import timeline_of, write_mcap, write_rerun
    from vrdemo.reasoner.taskgraph import plan_to_dict, plan_warnings, task_graph_from_results
    G = task_graph_from_results([res], model.rules)
    say(args, *plan_warnings(G))
    timeline = timeline_of(args.recording, res, plan_to_dict(G), allow_truncated=args.allow_truncated,
                           skip_bad_frames=args.skip_bad_frames)
    with contextlib.ExitStack() as outputs:       # both files appear at the end, or neither
        if args.rerun:
            write_rerun(timeline, outputs.enter_context(output_file(args.rerun, ".rrd")))
        if args.mcap:
            write_mcap(timeline, outputs.enter_context(output_file(args.mcap, ".mcap")))
    for out in (args.rerun, args.mcap):
        if out:
            print(out)
    return EXIT_OK


def cmd_learn(args) -> int:
    """The segments of a recording no known activity explains (:mod:`vrdemo.reasoner.unknown`), listed."""
    from vrdemo.reasoner.unknown import unknown_segments
    model = _model(args, extend=True)
    res = _reason_one(args, model, args.recording)
    _report(args, res)
    found = unknown_segments(res, model.rules, model=model)
    if args.json:
        print(json.dumps({"recording": str(args.recording), "unknown": [u.to_dict() for u in found]}, indent=1))
        return EXIT_OK
    if not found:
        print(f"{Path(args.recording).name}: every segment is explained by a known activity")
        return EXIT_OK
    print(f"{Path(args.recording).name}: {len(found)} segment{'s' if len(found) > 1 else ''} no known activity "
          f"explains (docs/unknown.md)")
    for u in found:
        what = (", ".join(f"{k} {v}" for k, v in u.pattern.items()) if u.pattern
                else f"{u.effect['effect']}({', '.join(u.effect['objects'])})" if u.effect else "")
        print(f"  {u.t_start:8.3f}-{u.t_end:.3f} s  {u.channel:<5}  recognised {u.activity or 'no activity'}; "
              f"{', '.join(u.objects) or '-'}; {what}")
        print(f"      {u.why}")
    return EXIT_OK


def cmd_online(args) -> int:
    """Live recognition (:mod:`vrdemo.live.app`): a file played here, a TCP server, or a file sent to one."""
    ways = [w for w, given in (("RECORDING", args.recording), ("--listen", args.listen), ("--send", args.send))
            if given]
    if len(ways) != 1:
        raise UsageError("online: give one of RECORDING (played here), --listen HOST:PORT (a server) or "
                         "--send REC HOST:PORT (to a server)" + (f"; got {' and '.join(ways)}" if ways else ""))
    token = args.token or os.environ.get("VRDEMO_TOKEN") or None
    if args.send:
        return _send(args, token)
    if args.out is not None:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise UsageError(f"--out {args.out}: is a file, not a folder")
        if not out.resolve().parent.is_dir():
            raise UsageError(f"--out {args.out}: its parent folder does not exist")
    from vrdemo.live.app import LiveOptions, listen, play
    options = LiveOptions(out_dir=Path(args.out) if args.out else None, min_frames=args.min_frames,
                          speed=args.speed, png=not args.no_png, view=args.view, token=token,
                          execute=args.execute, robot_seed=args.robot_seed,
                          keep_view=bool(args.recording and args.view))
    model = _model(args, extend=True)
    show = lambda line: print(line, flush=True)         # the events: the command's output
    if args.listen:
        host, port = args.listen
        summaries = listen(model, host, port, options, show)
        return EXIT_OK if all(s.reason is None for s in summaries) else EXIT_DIFFER
    from vrdemo.reasoner.pipeline import recording_id
    run = play(model, args.recording, recording_id(args.recording), options, show)
    _wrote(args, *run.summary.files)
    return EXIT_DIFFER if run.robot is not None and not run.robot.ok else EXIT_OK


def _send(args, token) -> int:
    """``online --send REC HOST:PORT``: the recording played to a server as a headset would."""
    path, where = args.send
    try:
        host, port = HostPort()(where)
    except argparse.ArgumentTypeError as e:
        raise UsageError(f"--send {where}: {e}") from None
    if not os.path.isfile(path):
        raise UsageError(f"--send {path}: no such file")
    from vrdemo.live.client import SendOptions, send
    result = send(path, host, port, SendOptions(speed=args.speed, token=token,
                                                log=None if quiet(args) else (lambda line: say(args, line))))
    for line in result.replies:
        print(line, flush=True)
    if not result.ok:
        print(f"vrdemo: error: {result.error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK


# ---------------------------------------------------------------------------

DESCRIPTION = ("vrdemo: reason over assembly demonstrations recorded in VR (spec v1 recordings),\n"
               "evaluate, train and check the activity model, query task graphs, simulate people and a robot.")
QUERY_HELP = "SPARQL query text, the name of a shipped query (ontology/queries/NAME.rq), or a .rq file"
REASON_EPILOG = """\
many recordings at once (on this machine's cores; --scheduler: on a Dask cluster):
  vrdemo reason recordings/ --out labels/ --frames --segments
  vrdemo reason 'data/*.jsonl.gz' --out plans/ --taskgraph .graphml --workers 4
  each recording's files are written to --out, named after it; a line a recording
  on standard output; a bad recording is said on its own line and the others go
  on (exit status 3 when some failed)."""


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="vrdemo", description=DESCRIPTION)
    from vrdemo import __version__
    ap.add_argument("--version", action="version", version=f"vrdemo {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=SubParser)
    sub.required = True
    from vrdemo.sim.commands import PERSON_COUNT, register      # light: imports nothing of the simulator
    from vrdemo.sim.robot.commands import register as register_robot
    add_command(sub, "demo", cmd_demo, "a simulated person assembles a truss, vrdemo understands it, a UR5 "
                "performs it: everything written to one folder", [
        ("--out", dict(default="vrdemo-demo", allowed="a folder (made if missing; its parent must exist)",
                       help="output folder")),
        ("--scene", dict(default="truss_small", allowed="a shipped scene's name, or a scene YAML file",
                         help="scene the person assembles (sim/scenes)")),
        ("--person", dict(type=Integer(1, PERSON_COUNT), default=3, metavar="N", help="simulated person")),
        ("--seed", dict(type=SEED, default=7, help="the person's seed")),
        ("--robot-seed", dict(type=SEED, default=1, help="the robot's table: parts moved up to 3 cm and "
                              "15 degrees from the person's (0: not moved)"))], reading=False)
    reason = add_command(sub, "reason", cmd_reason, "recognise the activities of a recording, or of many "
                         "at once", [
        ("recording", dict(nargs="*", metavar="RECORDING", allowed="a .jsonl or .jsonl.gz file; or several, "
                           "folders of them, glob patterns",
                           help="recording (.jsonl or .jsonl.gz, spec v1); several, a folder or a pattern: "
                                "each is reasoned on the workers, its outputs written to --out")),
        ("--example", dict(metavar="NAME", allowed="a shipped example's name (sim/examples)",
                           help="use a built-in example recording instead")),
        ("--out", dict(metavar="DIR", allowed="a folder (made if missing; its parent must exist)",
                       help="write each recording's outputs to DIR, named after it (NAME.frames.csv, "
                            "NAME.segments.json, NAME.facts.nt, NAME.taskgraph.json, NAME.timeline.png; NAME: "
                            "its file name up to the first dot), for the output options given alone, or "
                            "with another ending (--facts .ttl, --taskgraph .graphml)")),
        ("--frames", dict(metavar="CSV", nargs="?", const="", allowed="a .csv file, or - (standard output); "
                          "with --out: nothing",
                          help="write one row per frame (t,left,right,both,...)")),
        ("--segments", dict(metavar="JSON", nargs="?", const="", allowed="a .json file, or - (standard "
                            "output); with --out: nothing", help="write the segments")),
        ("--facts", dict(metavar="TTL|NT", nargs="?", const="", allowed="a .ttl or .nt file, or - (N-Triples "
                         "on standard output); with --out: nothing, .nt or .ttl",
                         help="write per-frame attributes and segments as RDF")),
        ("--taskgraph", dict(metavar="PATH", nargs="?", const="", allowed="a .json .ttl .nt .graphml .dot .xml "
                             "or .png file, or - (the plan's JSON on standard output); with --out: nothing, "
                             "or one of these endings",
                             help="write the plan (.json .ttl .nt .graphml .dot .xml .png; .xml: a "
                                  "BehaviorTree.CPP v4 behaviour tree)")),
        ("--png", dict(metavar="PNG", nargs="?", const="", allowed="a .png file; with --out: nothing",
                       help="write a timeline picture"))], batch=True)
    reason.epilog = REASON_EPILOG
    add_command(sub, "evaluate", cmd_evaluate, "compare recognised activities with a recording's truth", [
        ("recordings", dict(nargs="+", allowed="recordings (.jsonl, .jsonl.gz), folders of them, glob patterns",
                            help="recordings, folders of them or glob patterns (several: reasoned on the "
                                 "workers, scored together laid end to end in the order given)")),
        ("--json", dict(action="store_true", help="print the report as JSON")),
        ("--png", dict(metavar="PREFIX", allowed="a file name prefix in an existing folder",
                       help="write PREFIX_confusion.png and PREFIX_timeline.png")),
        ("--tolerance", dict(type=Integer(0, 90), default=0, metavar="FRAMES",
                             help="leave the frames within FRAMES of a change of the truth's label out of "
                                  "the frame scores (where a boundary depends on a threshold the recording "
                                  "leaves to the reader; 0: score every frame)"))], batch=True)
    add_command(sub, "train", cmd_train, "learn the activity model from labelled recordings or a table", [
        ("inputs", dict(nargs="+", allowed="recordings, folders of them or glob patterns, or one .csv/.arff table",
                        help="recordings with truth (several: each one's samples counted on the workers, "
                             "learnt once), or one CSV/ARFF table")),
        (("-o", "--output"), dict(required=True, allowed="a .json file, or - (standard output)",
                                  help="model file to write (JSON)")),
        ("--algorithm", dict(choices=["c45", "cart"], default="c45",
                             help="c45: Quinlan's C4.5 as Weka's J48 does it (the paper's); cart: "
                                  "scikit-learn's, for comparison (vrdemo check and --swrl need c45)")),
        ("--class", dict(dest="class_column", metavar="COLUMN", allowed="a column name of the table",
                         help="class column of a table (default: last)")),
        ("--learn-no-activity", dict(action=argparse.BooleanOptionalAction, default=True,
                                     help="count frames where both hands hold parts but truth names no "
                                          "two-hand activity as samples of no activity"))], model=False, batch=True)
    add_command(sub, "tree", cmd_tree, "show or export the activity model's trees", [
        ("model", dict(nargs="*", metavar="[show] MODEL", allowed="a model file, after an optional word show",
                       help="model file (default: the packaged one); 'show' may come first")),
        ("--dot", dict(metavar="DOT", allowed="a .dot or .gv file, or - (standard output)",
                       help="write the trees as Graphviz DOT")),
        ("--swrl", dict(action="store_true", help="print the trees as SWRL rules"))], model=False, reading=False)
    add_command(sub, "check", cmd_check, "cross-check the tree against the OWL/SWRL definitions", [
        ("--tolerate", dict(type=Integer(0), default=0, metavar="N",
                            help="exit 0 when at most N combinations disagree")),
        ("--json", dict(action="store_true", help="print the report as JSON"))], reading=False)
    add_command(sub, "taskgraph", cmd_taskgraph, "one plan from several demonstrations (merged)", [
        ("recordings", dict(nargs="+", allowed="recordings (.jsonl, .jsonl.gz), folders of them, glob patterns",
                            help="recordings of the same task, folders of them or glob patterns (several: "
                                 "reasoned on the workers, merged in the order given)")),
        (("-o", "--output"), dict(required=True, allowed="a .json .ttl .nt .graphml .dot .xml or .png file, "
                                  "or - (the plan's JSON on standard output)",
                                  help="plan (.json .ttl .nt .graphml .dot .xml .png; .xml: a "
                                       "BehaviorTree.CPP v4 behaviour tree)"))], batch=True)
    store_where = [
        ("--store", dict(metavar="DIR", allowed="a store folder (what vrdemo store makes)",
                         help="the on-disk RDF store (Oxigraph) that vrdemo store filled (docs/store.md)")),
        ("--endpoint", dict(metavar="URL", allowed="a SPARQL server's http:// or https:// address, without "
                            "credentials (VRDEMO_ENDPOINT_USER and VRDEMO_ENDPOINT_PASSWORD, "
                            "VRDEMO_ENDPOINT_TOKEN, or ~/.netrc give them)",
                            help="a SPARQL 1.1 server instead of --store (e.g. oxigraph serve's "
                                 "http://127.0.0.1:7878)")),
        ("--query-path", dict(metavar="PATH", allowed="a path under the endpoint, or a URL",
                              help="where the endpoint answers SPARQL queries (default: query, as "
                                   "oxigraph serve)"))]
    add_command(sub, "query", cmd_query, "SPARQL over a plan or facts (or a recording), or over every "
                "demonstration in a store", [
        ("source", dict(nargs="?", allowed="an RDF file (.ttl .nt .nq .trig .rdf .owl) or a recording; with "
                        "--store or --endpoint: the query",
                        help="RDF file (.ttl .nt) or a recording (reasoned on the fly); with --store or "
                             "--endpoint, the query instead")),
        ("query", dict(nargs="?", allowed="query text, a shipped query's name, or a .rq file", help=QUERY_HELP)),
        ("--query-file", dict(metavar="RQ", allowed="a file of SPARQL text", help="read the query from a file")),
        ("--format", dict(choices=["table", "csv", "json"], default="table",
                          help="table: aligned columns, prefixed names; csv or json: SPARQL results")),
        ("--bind", dict(action="append", metavar="VAR=VALUE",
                        allowed="VAR=VALUE (an IRI, a prefixed name such as data:demo/step/3, or text); repeatable",
                        help="bind a query variable")),
        *store_where,
        ("--graph", dict(metavar="ID", allowed="a stored demonstration's name (as vrdemo store printed it)",
                         help="with --store or --endpoint: query this demonstration's graph alone "
                              "(default: every demonstration stored)"))])
    add_command(sub, "store", cmd_store, "put demonstrations' plans and facts into an RDF store, one named "
                "graph each, for vrdemo query to run over all of them", [
        ("sources", dict(nargs="+", metavar="SOURCE",
                         allowed="RDF files (.ttl .nt .n3 .rdf .owl .jsonld: a plan or facts), recordings "
                                 "(.jsonl, .jsonl.gz), folders of them, glob patterns",
                         help="a plan (vrdemo reason --taskgraph plan.ttl), facts (--facts), or a recording "
                              "(reasoned here, its plan stored); the demonstration is the one the file names, "
                              "a recording's its file name up to the first dot; stored again, its graph is "
                              "replaced")),
        ("--store", dict(metavar="DIR", allowed="a folder (made if missing; its parent must exist): empty, or a "
                         "store vrdemo store made",
                         help="the on-disk RDF store (Oxigraph, embedded: nothing to start) to put them in "
                              "(docs/store.md)")),
        store_where[1],
        ("--store-path", dict(metavar="PATH", allowed="a path under the endpoint, or a URL",
                              help="where the endpoint takes graphs (SPARQL 1.1 Graph Store Protocol; default: "
                                   "store, as oxigraph serve)")),
        store_where[2]])
    add_command(sub, "import", cmd_import, "a ROS bag (ROS 1, or ROS 2 in sqlite3 or MCAP storage) as a "
                "recording, its frames and topics named by a map file (docs/interop.md)", [
        ("bag", dict(metavar="BAG", allowed="a ROS 1 .bag file, a ROS 2 bag folder, or a ROS 2 bag's .mcap or "
                     ".db3 file", help="the bag: poses from /tf, /tf_static and PoseStamped topics, grips from "
                                       "JointState, Float32, Float64 or Bool topics")),
        (("-o", "--output"), dict(required=True, allowed="a .jsonl or .jsonl.gz file",
                                  help="the recording to write (format v1)")),
        ("--map", dict(required=True, metavar="RIG.yaml", allowed="a map file (YAML, docs/interop.md)",
                       help="which tf frames are the hands and the parts, which topics the grips, the table's "
                            "frame, the rate and the gap allowed"))],
                model=False, reading=False, rules=False, progress=True)
    add_command(sub, "export", cmd_export, "a recording, its labels, segments and plan for Rerun's viewer "
                "or Foxglove (docs/interop.md)", [
        ("recording", dict(allowed="a .jsonl or .jsonl.gz file", help="recording (.jsonl or .jsonl.gz, spec v1)")),
        ("--rerun", dict(metavar="OUT.rrd", allowed="a .rrd file", help="write a Rerun recording")),
        ("--mcap", dict(metavar="OUT.mcap", allowed="a .mcap file",
                        help="write an MCAP file with Foxglove's schemas"))])
    add_command(sub, "learn", cmd_learn, "list the segments of a recording that no known activity explains "
                "(an attribute pattern no definition covers, an effect no activity produces): the first step "
                "of learning a new one (docs/unknown.md)", [
        ("recording", dict(allowed="a .jsonl or .jsonl.gz file", help="recording (.jsonl or .jsonl.gz, spec v1)")),
        ("--json", dict(action="store_true", help="print them as JSON"))])
    add_command(sub, "online", cmd_online, "recognise a demonstration while it happens: a recording played "
                "here, or headsets' recordings over TCP; the robot may follow (docs/live.md)", [
        ("recording", dict(nargs="?", metavar="RECORDING", allowed="a .jsonl or .jsonl.gz file",
                           help="play this recording here at its own rate (--speed), as if it were live")),
        ("--listen", dict(type=HostPort(), metavar="HOST:PORT",
                          help="serve live sessions over TCP, one a connection (docs/live-protocol.md); "
                               "beyond loopback only with --token")),
        ("--send", dict(nargs=2, metavar=("REC", "HOST:PORT"), allowed="a recording, then HOST:PORT",
                        help="play recording REC to a server at HOST:PORT, as a headset would")),
        ("--speed", dict(type=Speed(), default=1.0, metavar="X",
                         help="play recordings X times faster than they were recorded (0: as fast as they go)")),
        ("--out", dict(metavar="DIR", allowed="a folder (made if missing; its parent must exist)",
                       help="a folder per session in DIR: its events as JSON lines as they happen "
                            "(NAME.events.jsonl), and at the end the recording as received and the files "
                            "vrdemo reason --out writes")),
        ("--no-png", dict(action="store_true", help="leave the timeline picture out of each session's files")),
        ("--view", dict(type=HostPort(port_only=True), metavar="[HOST:]PORT",
                        help="serve a live page of the sessions on PORT (loopback; another HOST needs --token); "
                             "with a RECORDING it stays up after the end, until Ctrl-C")),
        ("--token", dict(metavar="TOKEN", allowed="one word of printable characters",
                         help="what every client and browser must give (default: VRDEMO_TOKEN); needed to "
                              "listen or serve the page beyond loopback")),
        ("--execute", dict(action="store_true",
                           help="the simulated UR5 performs each plan step as soon as the person has finished "
                                "it; its report at the end (needs PyBullet)")),
        ("--robot-seed", dict(type=SEED, default=1, help="the robot's table, as vrdemo execute --seed")),
        ("--min-frames", dict(type=Integer(1), default=1, metavar="N",
                              help="smoothing: merge segments shorter than N frames (1: none); each segment "
                                   "is then said up to N frames later"))], reading=False)
    # the simulator's commands are listed even without pybullet: running one says what is missing (main)
    register(sub)
    register_robot(sub)
    return ap


def _missing_simulator(e: ModuleNotFoundError, command: str) -> bool:
    """Whether ``e`` is a module the simulator needs and the reasoner does not (then it is said in one line)."""
    top = (e.name or "").split(".")[0]
    if top not in SIMULATOR_MODULES:
        return False
    print(f"vrdemo: error: vrdemo {command} needs PyBullet (module {top}), which is not installed; "
          f"install it with: python3 -m pip install {SIMULATOR_MODULES[top]}", file=sys.stderr)
    return True


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with fewer_collections():
            return int(args.func(args) or 0)
    except ModuleNotFoundError as e:
        if _missing_simulator(e, args.command):
            return EXIT_BAD_INPUT
        raise
    except FileNotFoundError as e:
        print(f"vrdemo: error: {e.filename}: no such file", file=sys.stderr)
        return EXIT_BAD_INPUT
    except IsADirectoryError as e:
        print(f"vrdemo: error: {e.filename}: is a folder", file=sys.stderr)
        return EXIT_BAD_INPUT
    except PermissionError as e:
        print(f"vrdemo: error: {e.filename}: permission denied", file=sys.stderr)
        return EXIT_BAD_INPUT
    except VrdemoError as e:            # the project's own errors: one line, exit 2
        print(f"vrdemo: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("vrdemo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
