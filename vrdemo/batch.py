"""Many recordings at once: on this machine's cores, or on a Dask cluster.

``vrdemo reason``, ``evaluate``, ``train`` and ``taskgraph`` take recordings,
folders of them and glob patterns (:func:`vrdemo.options.expand_recordings`),
and map a *job* over them: a picklable callable that does one recording's
work and nothing else (:class:`ReasonJob`: reason it, write its outputs, keep
its result; :class:`SamplesJob`: count its training samples). :func:`run`
maps it

* in this process, one recording after another, with one worker
  (``--workers 1``, or a batch of one recording);
* by default on worker processes of this machine, one a core, one thread
  each (``distributed.LocalCluster``, started and stopped by the command);
* on a Dask cluster (``--scheduler tcp://HOST:PORT``, or
  ``DASK_SCHEDULER_ADDRESS``): its workers need vrdemo installed, and see the
  recordings and ``--out`` under the same paths as this machine.

Results come back in the order of the inputs, whatever order the workers
finish in, so a command writes the same with any number of workers, byte for
byte: evaluate lays the recordings end to end in the order given, taskgraph
merges them in that order, and train adds the recordings' samples (counts,
so their order does not change the model). A recording that cannot be done
is an :class:`Outcome` whose ``error`` is the one line the command would say
of it alone (the file, the line and the field); the others go on.

A worker that dies (killed, out of memory) loses the recordings it was on to
the other workers: Dask runs them again there (a recording on which
:data:`ALLOWED_FAILURES` workers died is reported as failed). Every output
is written under a temporary name and renamed into place whole
(:mod:`vrdemo.reasoner.atomic`), so a recording done again writes its files
once more, whole, and a killed worker's temporary files are removed at the end
(:func:`remove_leftovers`). Only this module imports Dask; the reasoner never does.
"""
from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from vrdemo.options import (STDOUT, ProgressLine, SchedulerAddress, UsageError, detail, fewer_collections,
                            quiet, say, want_progress)
from vrdemo.reasoner.errors import VrdemoError

__all__ = ["SCHEDULER_ENV", "ALLOWED_FAILURES", "EXIT_SOME_FAILED", "OUTPUT_NAMES", "BatchError", "Outcome",
           "ReasonJob", "Reasoned", "SamplesJob", "default_workers", "scheduler_address", "run",
           "output_name", "remove_leftovers", "reason_many", "evaluate_many", "train_many", "taskgraph_many"]

#: The environment variable that names a Dask scheduler (Dask's own name for it).
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
#: How many workers may die on one recording before it is reported as failed (Dask's allowed-failures).
ALLOWED_FAILURES = 3
#: Exit status when some recordings failed and the others were done (all failed: 2, as bad input).
EXIT_SOME_FAILED = 3
EXIT_ALL_FAILED = 2
#: ``reason --out DIR``: each output's file, ``NAME.<this><ending>`` (NAME: the recording's name).
OUTPUT_NAMES = {"frames": "frames", "segments": "segments", "facts": "facts", "taskgraph": "taskgraph",
                "png": "timeline"}
#: The ending of each output's file when the option is given alone.
DEFAULT_ENDINGS = {"frames": ".csv", "segments": ".json", "facts": ".nt", "taskgraph": ".json", "png": ".png"}
#: A local cluster's scheduler: no dashboard, and its HTTP server (health, metrics) on a free port, never
#: a warning that Dask's usual port is taken.
QUIET_SCHEDULER = {"dashboard_address": ":0", "scheduler_kwargs": {"dashboard": False}}
#: A local cluster's workers without Dask's sampling profiler (every 10 ms) and GIL monitor (every
#: 1 ms): both take the interpreter from the recording being reasoned, for pictures nobody looks at here.
QUIET_WORKERS = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.system-monitor.gil.enabled": False}
#: How long to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = "10s"
#: How many Dask tasks a worker gets (recordings are grouped into tasks: :func:`task_groups`).
TASKS_PER_WORKER = 8
#: The shipped example each worker reasons first, so that imports and first use are not a recording's time.
WARM_UP_EXAMPLE = "screw_p1"


class BatchError(VrdemoError, RuntimeError):
    """The batch cannot run (no Dask scheduler answers at the address given)."""


@dataclass
class Outcome:
    """What became of one recording: the job's ``value`` or one line saying why it failed (``error``).

    ``frames`` read, ``notes``: lines for stderr (what was read, warnings), ``seconds`` the job took.
    """
    path: str
    value: Any = None
    frames: int = 0
    notes: tuple = ()
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Reasoned:
    """A recording reasoned with its outputs written (``reason --out``): what the summary line says."""
    frames: int
    segments: int
    joins: int


def output_name(path, what: str, ending: str) -> str:
    """The file ``reason --out`` writes an output of a recording to: its name (the file name up to the
    first dot), the output's, the ending.

    >>> output_name("data/truss_p1.jsonl.gz", "png", ".png")
    'truss_p1.timeline.png'
    """
    return f"{Path(str(path)).name.split('.')[0]}.{OUTPUT_NAMES[what]}{ending}"


@dataclass(frozen=True)
class ReasonJob:
    """Reason one recording with ``model``; what ``reason``, ``evaluate`` and ``taskgraph`` map.

    ``keep``: the value is the :class:`~vrdemo.reasoner.pipeline.ReasonResult` (else a
    :class:`Reasoned`); ``truth``: a recording without truth, or with a label the rules do not know,
    fails (evaluate); ``out`` and ``outputs``: the folder and the ``(output, ending)`` pairs written there.
    """
    model: Any
    allow_truncated: bool = False
    skip_bad_frames: bool = False
    min_frames: int = 1
    keep: bool = False
    truth: bool = False
    out: str | None = None
    outputs: tuple = ()

    def __call__(self, path) -> tuple[Any, int, tuple]:
        from vrdemo.reasoner.pipeline import reason
        from vrdemo.reasoner.report import report_lines
        files = {what: os.path.join(self.out, output_name(path, what, ending)) for what, ending in self.outputs}
        notes: list = []
        with contextlib.ExitStack() as stack:     # a recording's outputs appear at the end, or none does
            from vrdemo.reasoner.atomic import atomic_path
            tmp = {what: stack.enter_context(atomic_path(f)) for what, f in files.items()}
            res = reason(path, self.model, allow_truncated=self.allow_truncated,
                         skip_bad_frames=self.skip_bad_frames, min_frames=self.min_frames,
                         frames_csv=tmp.get("frames"), facts=tmp.get("facts"))
            if self.truth:
                from vrdemo.reasoner.evaluate.recordings import EvaluationError, check_truth_labels
                if res.truth is None:
                    raise EvaluationError(f"{path}: has no `truth` labels to evaluate against")
                check_truth_labels(path, res, self.model.rules)
            notes += report_lines(res)
            self._write(res, path, tmp, notes)
        value = res if self.keep else Reasoned(res.frames, len(res.segments), len(res.snaps))
        return value, res.frames, tuple(notes)

    def _write(self, res, path, tmp, notes) -> None:
        """The outputs written after the pass, as ``vrdemo reason REC --segments ... --png ...`` writes them."""
        rules = self.model.rules
        if "segments" in tmp:
            from vrdemo.reasoner.report import segments_document, write_json
            write_json(tmp["segments"], segments_document(res, path))
        if "taskgraph" in tmp:
            from vrdemo.reasoner.taskgraph import plan_warnings, task_graph_from_results, write_task_graph
            G = task_graph_from_results([res], rules)
            write_task_graph(G, tmp["taskgraph"], rules)
            notes += plan_warnings(G)
        if "png" in tmp:
            from vrdemo.reasoner.plots import plot_result_timeline
            plot_result_timeline(res, tmp["png"], rules)

    def warm(self) -> None:
        """Imports and first use (numba's compiled kernels), on a shipped example; nothing written."""
        from vrdemo.reasoner.pipeline import reason
        from vrdemo.sim.examples import example_path
        reason(example_path(WARM_UP_EXAMPLE), self.model)


@dataclass(frozen=True)
class SamplesJob:
    """Count one recording's training samples (its attribute table, per attribute code and activity);
    what ``train`` maps: the value is a :class:`~vrdemo.reasoner.tree.training.SampleSet`."""
    rules: Any
    no_activity: bool = True
    allow_truncated: bool = False
    skip_bad_frames: bool = False

    def __call__(self, path) -> tuple[Any, int, tuple]:
        from vrdemo.reasoner.tree import samples_from_recordings
        samples, frames = samples_from_recordings([path], self.rules, no_activity=self.no_activity,
                                                  allow_truncated=self.allow_truncated,
                                                  skip_bad_frames=self.skip_bad_frames)
        return samples, frames, ()

    def warm(self) -> None:
        from vrdemo.reasoner.tree import samples_from_recordings
        from vrdemo.sim.examples import example_path
        samples_from_recordings([example_path(WARM_UP_EXAMPLE)], self.rules)


# --------------------------------------------------------------------------- one recording

def error_line(e: BaseException, path) -> str | None:
    """What the command says of a recording that failed with ``e`` (as :func:`vrdemo.cli.main` says it,
    without ``vrdemo: error: ``), or None for an error that is no recording's (a bug: it is raised)."""
    if isinstance(e, VrdemoError):
        return str(e)
    if isinstance(e, FileNotFoundError):
        return f"{e.filename or path}: no such file"
    if isinstance(e, IsADirectoryError):
        return f"{e.filename or path}: is a folder"
    if isinstance(e, PermissionError):
        return f"{e.filename or path}: permission denied"
    if isinstance(e, OSError):
        return f"{e.filename or path}: cannot be read ({e.strerror or e})"
    return None


def run_one(path, job) -> Outcome:
    """``job(path)`` as an :class:`Outcome`; what a worker runs for each recording."""
    started = time.perf_counter()
    try:
        with fewer_collections():
            value, frames, notes = job(path)
    except Exception as e:  # noqa: BLE001 - the recording's own errors are its outcome; the rest are raised
        said = error_line(e, path)
        if said is None:
            raise
        return Outcome(str(path), error=" ".join(said.split()), seconds=time.perf_counter() - started)
    return Outcome(str(path), value, frames, notes, seconds=time.perf_counter() - started)


def _the_job(job):
    return job


def run_group(paths, job) -> list[Outcome]:
    """:func:`run_one` over several recordings, one Dask task: a task costs the scheduler and the
    command's process about a millisecond and a recording here tens of them, so tasks of one
    recording each would keep those two busy beside the workers."""
    return [run_one(p, job) for p in paths]


def task_groups(n: int, workers: int) -> list[list[int]]:
    """The recordings' indices in groups of consecutive ones, one Dask task each: about
    :data:`TASKS_PER_WORKER` tasks a worker, so that the last ones finish close together and a
    worker that dies loses little."""
    size = max(1, -(-n // (max(workers, 1) * TASKS_PER_WORKER)))
    return [list(range(i, min(i + size, n))) for i in range(0, n, size)]


def _warm(job) -> bool:
    """``job.warm()``; whether it worked (a warm-up is worth having, not needing: a failure only costs time)."""
    try:
        with fewer_collections():
            job.warm()
    except Exception:  # noqa: BLE001 - e.g. an install without the shipped examples
        return False
    return True


# --------------------------------------------------------------------------- many

def default_workers() -> int:
    """This machine's cores (those this process may run on)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def scheduler_address(scheduler: str | None = None, workers: int | None = None) -> str | None:
    """The Dask scheduler to run on: ``scheduler`` (``--scheduler``); else, unless ``workers`` was given,
    :data:`SCHEDULER_ENV` when it is set; None: this machine."""
    if scheduler:
        return scheduler
    env = os.environ.get(SCHEDULER_ENV, "").strip()
    if workers is not None or not env:
        return None
    try:
        return SchedulerAddress()(env)
    except Exception:  # noqa: BLE001 - argparse's ArgumentTypeError, said in the user's words
        raise UsageError(f"{SCHEDULER_ENV}={env}: must be a Dask scheduler's address, tcp://HOST:PORT "
                         f"(or unset it to use this machine's cores)") from None


class _InOrder:
    """Hands outcomes on in the order of the inputs, each as soon as those before it are in."""

    def __init__(self, n: int, each: Callable | None):
        self.outcomes: list = [None] * n
        self.next = 0
        self.each = each

    def put(self, i: int, outcome: Outcome) -> None:
        self.outcomes[i] = outcome
        while self.next < len(self.outcomes) and self.outcomes[self.next] is not None:
            if self.each is not None:
                self.each(self.outcomes[self.next])
            self.next += 1


class BatchProgress(ProgressLine):
    """Recordings done of the total, frames a second, and how many failed."""

    def __init__(self, label: str, total: int, enabled: bool):
        super().__init__()
        self.label, self.total, self.enabled = label, total, enabled
        self.count = self.frames = self.failed = 0
        self.t0 = time.monotonic()

    def start(self) -> None:
        self.t0 = time.monotonic()

    def __call__(self, outcome: Outcome) -> None:
        self.count += 1
        self.frames += outcome.frames
        self.failed += not outcome.ok
        if self.enabled:
            rate = self.frames / max(time.monotonic() - self.t0, 1e-9)
            self.show(f"{self.label}: {self.count:,}/{self.total:,} recordings, {self.frames:,} frames "
                      f"({rate:,.0f} frames/s)" + (f", {self.failed} failed" if self.failed else ""),
                      final=self.count == self.total)


def run(job, paths: Sequence, *, workers: int | None = None, scheduler: str | None = None,
        each: Callable | None = None, progress: Callable | None = None,
        log: Callable | None = None) -> list[Outcome]:
    """``job`` over ``paths``: one :class:`Outcome` a recording, in the order of ``paths``.

    ``workers``: worker processes of this machine (default: its cores; 1, or one recording: in this
    process); ``scheduler``: a Dask scheduler's address (see :func:`scheduler_address`). ``each`` is
    called with every outcome in the order of ``paths`` as soon as those before it are in,
    ``progress`` with every outcome as it comes in, ``log`` with lines of timings.
    """
    paths = [str(p) for p in paths]
    log = log or (lambda line: None)
    address = scheduler_address(scheduler, workers)
    n_workers = max(1, min(workers or default_workers(), len(paths)))
    order = _InOrder(len(paths), each)
    started = time.perf_counter()
    if address is None and n_workers == 1:
        _warm(job)
        log(f"ready in {time.perf_counter() - started:.2f} s (1 worker: this process)")
        ready = time.perf_counter()
        if progress is not None and hasattr(progress, "start"):
            progress.start()
        for i, p in enumerate(paths):
            outcome = run_one(p, job)
            order.put(i, outcome)
            if progress is not None:
                progress(outcome)
    else:
        ready = _on_dask(job, paths, n_workers, address, order, progress, log, started)
    seconds = time.perf_counter() - ready
    frames = sum(o.frames for o in order.outcomes)
    log(f"batch: {len(paths):,} recordings, {frames:,} frames in {seconds:.3f} s "
        f"({frames / max(seconds, 1e-9):,.0f} frames/s, {seconds / max(len(paths), 1) * 1e3:.2f} ms a recording)")
    return order.outcomes


def _client(address: str | None, n_workers: int, stack: contextlib.ExitStack):
    import dask
    from distributed import Client, LocalCluster
    if address is not None:
        try:
            return stack.enter_context(Client(address, timeout=CONNECT_TIMEOUT))
        except (OSError, TimeoutError) as e:
            raise BatchError(f"{address}: no Dask scheduler answers there ({' '.join(str(e).split())[:120]}); "
                             f"start one (dask scheduler, then dask worker {address}), or leave --scheduler "
                             f"and {SCHEDULER_ENV} out to use this machine's cores") from None
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES, **QUIET_WORKERS}):
        cluster = stack.enter_context(LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                                   silence_logs=logging.CRITICAL, **QUIET_SCHEDULER))
    return stack.enter_context(Client(cluster))


def _on_dask(job, paths, n_workers, address, order: _InOrder, progress, log, started) -> float:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker
    with contextlib.ExitStack() as stack:
        client = _client(address, n_workers, stack)
        # the job as a task's result, not scattered data: when the worker holding it dies, the
        # scheduler computes it again (scattered data would be lost, and with it the batch)
        job_f = client.submit(_the_job, job, pure=False)
        client.replicate([job_f])
        workers = list(client.scheduler_info()["workers"])
        where = address or "this machine"
        try:                                      # imports and first use on every worker, before the clock
            client.gather([client.submit(_warm, job_f, workers=[w], allow_other_workers=False, pure=False)
                           for w in workers])
        except Exception as e:  # noqa: BLE001 - the workers cannot even load the job
            raise BatchError(f"the Dask workers at {where} cannot run vrdemo ({' '.join(str(e).split())[:160]}); "
                             f"install this vrdemo on them") from None
        log(f"ready in {time.perf_counter() - started:.2f} s ({len(workers)} Dask workers on {where})")
        ready = time.perf_counter()
        if progress is not None and hasattr(progress, "start"):
            progress.start()
        groups = task_groups(len(paths), len(workers))
        futures = client.map(run_group, [[paths[i] for i in g] for g in groups], job=job_f, retries=1,
                             pure=False)
        index = {f.key: g for f, g in zip(futures, groups)}
        for fut in as_completed(futures):
            group = index[fut.key]
            try:
                outcomes = fut.result()
            except KilledWorker:
                outcomes = [Outcome(paths[i], error=f"{paths[i]}: the worker doing it died {ALLOWED_FAILURES} "
                                                    f"times (out of memory?); left out") for i in group]
            fut.release()
            for i, outcome in zip(group, outcomes):
                order.put(i, outcome)
                if progress is not None:
                    progress(outcome)
        job_f.release()                           # before the workers go: no lost data to be told of
        return ready


def remove_leftovers(folder, names) -> list[str]:
    """Remove the temporary files of ``names`` in ``folder`` that a killed worker left (hidden files
    ``.NAME...part...``); returns what was removed."""
    stems = {Path(n).stem for n in names}
    removed = []
    for f in Path(folder).iterdir():
        n = f.name
        if n.startswith(".") and ".part" in n and any(n.lstrip(".").startswith(s + ".") for s in stems):
            with contextlib.suppress(OSError):
                f.unlink()
                removed.append(str(f))
    return removed


# --------------------------------------------------------------------------- the commands' side

def _say_outcome(args, prog, extra: Callable | None = None) -> Callable:
    def each(o: Outcome) -> None:
        prog.clear()
        if o.error is not None:
            print(f"vrdemo: error: {o.error}", file=sys.stderr, flush=True)
        else:
            say(args, *o.notes)
            if extra is not None:
                extra(o)
    return each


def run_for(args, job, paths, label: str, extra: Callable | None = None) -> list[Outcome]:
    """:func:`run` with a command's options (``--workers``, ``--scheduler``), its progress and its
    lines on stderr: each failure's, each recording's notes (in the order of the inputs)."""
    prog = BatchProgress(label, len(paths), want_progress(args))
    try:
        return run(job, paths, workers=getattr(args, "workers", None), scheduler=getattr(args, "scheduler", None),
                   each=_say_outcome(args, prog, extra), progress=prog, log=lambda line: detail(args, line))
    finally:
        prog.done()


def finish(outcomes: Sequence[Outcome], done: str) -> int:
    """Say how many recordings failed; the exit status: 0 none, :data:`EXIT_SOME_FAILED` some,
    :data:`EXIT_ALL_FAILED` all. ``done``: what became of the others (``reasoned``)."""
    failed = sum(1 for o in outcomes if not o.ok)
    if not failed:
        return 0
    n = len(outcomes)
    if failed == n:
        print(f"vrdemo: error: all {n} recordings failed (each said above)", file=sys.stderr, flush=True)
        return EXIT_ALL_FAILED
    print(f"vrdemo: {failed} of {n} recordings failed (each said above); the other {n - failed} were {done}",
          file=sys.stderr, flush=True)
    return EXIT_SOME_FAILED


def _reading(args) -> dict:
    return dict(allow_truncated=args.allow_truncated, skip_bad_frames=args.skip_bad_frames)


def reason_outputs(args, outputs) -> list[tuple[str, str]]:
    """``reason --out``: the ``(output, ending)`` pairs asked for; ``outputs`` is the command's table
    (option, attribute, endings allowed, ...). Each option is given alone or with an ending."""
    asked = []
    for opt, attr, exts, *_ in outputs:
        value = getattr(args, attr, None)
        if value is None:
            continue
        if args.out is None:
            raise UsageError(f"{opt}: with several recordings, give --out DIR and {opt} alone: each "
                             f"recording's file is written there, named after it")
        ending = value or DEFAULT_ENDINGS[attr]
        if ending.lower() not in exts:
            raise UsageError(f"{opt} {value}: with --out, give {opt} alone, or the ending of its files "
                             f"({' '.join(exts)}); each recording's file is named after it")
        asked.append((attr, ending.lower()))
    if args.out is not None and not asked:
        raise UsageError(f"--out {args.out}: say what to write there ("
                         + ", ".join(opt for opt, *_ in outputs) + ")")
    return asked


def reason_many(args, paths, model: Callable, outputs) -> int:
    """``vrdemo reason`` over several recordings (or with ``--out``): each recording's outputs in
    ``--out``, and a line a recording on stdout. ``model()`` gives the model, after the options are checked."""
    asked = reason_outputs(args, outputs)
    out = None
    names: list = []
    if args.out is not None:
        out = Path(args.out)
        if args.out == STDOUT or (out.exists() and not out.is_dir()):
            raise UsageError(f"{args.out}: --out must be a folder")
        if not out.resolve().parent.is_dir():
            raise UsageError(f"{args.out}: folder {out.resolve().parent} does not exist")
        seen: dict = {}
        for p in paths:
            name = output_name(p, "frames", "")
            if name in seen and seen[name] != p:
                raise UsageError(f"{seen[name]} and {p}: two recordings of the same name would write the same "
                                 f"files in {args.out}; rename one, or reason them into different folders")
            seen[name] = p
        names = [output_name(p, what, ending) for p in paths for what, ending in asked]
    m = model()
    if out is not None:
        out.mkdir(exist_ok=True)
    job = ReasonJob(m, **_reading(args), min_frames=args.min_frames,
                    out=str(out.resolve()) if out is not None else None, outputs=tuple(asked))

    def line(o: Outcome) -> None:
        r = o.value
        print(f"{o.path}: {r.frames:,} frames, {r.segments} segments, {r.joins} join{'' if r.joins == 1 else 's'}",
              flush=True)
        detail(args, *(f"wrote {os.path.join(args.out, output_name(o.path, what, ending))}"
                       for what, ending in asked))

    try:
        outcomes = run_for(args, job, paths, "reason", line)
    finally:
        if out is not None:
            remove_leftovers(out, names)
    return finish(outcomes, "reasoned" + (f" into {args.out}" if out is not None else ""))


def evaluate_many(args, paths, model) -> tuple[Any, int]:
    """``vrdemo evaluate`` over several recordings: ``(Evaluation or None, exit status)``; the
    recordings that can be are scored together, laid end to end in the order given."""
    from vrdemo.reasoner.evaluate import evaluate_recordings
    job = ReasonJob(model, **_reading(args), min_frames=args.min_frames, keep=True, truth=True)
    outcomes = run_for(args, job, paths, "evaluate")
    results = [o.value for o in outcomes if o.ok]
    status = finish(outcomes, "scored")
    if not results:
        return None, status
    return evaluate_recordings(results, lambda res: res, model.rules, tolerance=args.tolerance), status


def train_many(args, paths, rules, info: dict) -> tuple[Any, int]:
    """``vrdemo train`` on several recordings: each one's samples counted apart (in parallel), added
    up, learnt once: ``(Training or None, exit status)``. The model is the one a serial run learns."""
    from vrdemo.reasoner.tree import SampleSet, train_from_samples
    job = SamplesJob(rules, no_activity=args.learn_no_activity, **_reading(args))
    outcomes = run_for(args, job, paths, "train")
    done = [o for o in outcomes if o.ok]
    status = finish(outcomes, "learnt from")
    if not done:
        return None, status
    samples = SampleSet()
    for o in done:
        samples.update(o.value)
    frames = sum(o.frames for o in done)
    return train_from_samples(samples, frames, rules, algorithm=args.algorithm, info=info), status


def taskgraph_many(args, paths, model) -> tuple[list, int]:
    """``vrdemo taskgraph`` on several recordings: their results in the order given (those that could
    be reasoned), and the exit status."""
    job = ReasonJob(model, **_reading(args), min_frames=args.min_frames, keep=True)
    outcomes = run_for(args, job, paths, "taskgraph")
    return [o.value for o in outcomes if o.ok], finish(outcomes, "merged")
