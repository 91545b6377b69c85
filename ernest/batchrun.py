"""Running a batch (:mod:`ernest.batch`) on workers: in this process (``--jobs 1``), a local
process pool (``--jobs N``), or a Dask distributed cluster (``--dask local``,
``--scheduler tcp://HOST:PORT``; docs/scaling.md); progress on stderr, the table and the
index written as results come in.

Exit status of a batch (docs/batch.md): 0 when every input has a result, 1 when some
inputs failed (their one-line errors are in the table), 2 when none has a result.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from . import batch
from .cliutil import progress_bar
from .errors import UsageError

#: how to install the optional extra the distributed runs need
DASK_HINT = "pip install 'ernest[dask]'  (Dask distributed)"


@dataclass
class BatchSettings:
    kb: str
    inputs: list
    out: str
    jobs: int = 1
    threads: int = 0                 # per worker (``--threads``); 0 leaves the libraries' default
    resume: bool = False
    html: bool = False
    json: bool = False
    scheduler: str | None = None     # a scheduler's address, or "local" for a LocalCluster
    inputs_by: str = "auto"          # "path", "value" or "auto"
    modules: tuple = ()
    options: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------- workers

def _watch_parent() -> None:
    """In a pool worker: exit when the batch that started it is gone (killed), instead of
    waiting for work forever."""
    import threading
    parent = os.getppid()

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)
    threading.Thread(target=watch, daemon=True, name="ernest-parent-watch").start()


def local_outcomes(tasks, jobs: int):
    """Run ``tasks`` here (``jobs == 1``) or in a pool of ``jobs`` processes; yield the
    outcomes as they complete."""
    tasks = list(tasks)
    if jobs <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield batch.run_task(t)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed
    first = tasks[0]
    # Forked workers inherit the thread setting; OpenCV can hang when a forked child
    # resizes the thread pool its parent started, so the parent sets it first.
    batch.limit_threads(first.threads)
    try:  # forked workers inherit the loaded KB
        batch._kb(first.kb, first.kb_text, first.modules)
    except Exception:  # noqa: BLE001 - the task reports it
        pass
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), initializer=_watch_parent) as pool:
        futures = [pool.submit(batch.run_task, t) for t in tasks]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


#: Dask settings of our own LocalCluster (``--dask local``; a user's scheduler keeps theirs):
#: its periodic housekeeping less often, as each wake-up takes the GIL from the analysis
#: running in the worker, and no statistical profiler (it samples the task's stack every
#: 10 ms for a dashboard we do not start: 6-13 % more CPU per task, docs/scaling.md)
LOCAL_CLUSTER_CONFIG = {"distributed.admin.tick.interval": "200ms",
                        "distributed.worker.memory.monitor-interval": "1s",
                        "distributed.admin.system-monitor.interval": "2s",
                        "distributed.worker.profile.enabled": False}


def dask_client(address: str, workers: int):
    """A ``distributed.Client`` of the scheduler at ``address``, or of a new ``LocalCluster``
    of ``workers`` single-threaded worker processes (``address == "local"``)."""
    try:
        import distributed
    except ImportError:
        raise UsageError(f"--scheduler and --dask need Dask: {DASK_HINT}") from None
    import logging
    if address == "local":
        import dask
        with _forked_workers(), dask.config.set(LOCAL_CLUSTER_CONFIG):
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                               processes=True, dashboard_address=None,
                                               silence_logs=logging.ERROR)
        return distributed.Client(cluster)
    try:
        return distributed.Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(f"--scheduler {address}: cannot connect: {' '.join(str(exc).split())}") from None


def _forkserver_modules() -> list | None:
    """The modules our fork server imports for a LocalCluster's workers, or None where
    the user configured another start method, fork servers are missing, or Dask is."""
    import importlib.util
    import multiprocessing
    if "forkserver" not in multiprocessing.get_all_start_methods() or \
            importlib.util.find_spec("distributed") is None:
        return None
    import dask
    if dask.config.get(_METHOD_KEY, "spawn") != "spawn":
        return None
    from .domains import registered_domains
    return ["distributed", "ernest.batch", "ernest.api", *sorted(set(registered_domains().values()))]


_METHOD_KEY = "distributed.worker.multiprocessing-method"


def prestart_local_workers() -> None:
    """Start the fork server of ``--dask local``'s workers now: it imports the engine, the
    domains and Dask while this process loads the KB and lists the inputs, instead of after
    (the workers are forked from it when the cluster starts)."""
    modules = _forkserver_modules()
    if modules is None:
        return
    import multiprocessing
    import multiprocessing.forkserver
    multiprocessing.get_context("forkserver").set_forkserver_preload(modules)
    multiprocessing.forkserver.ensure_running()


def _forked_workers():
    """Start a LocalCluster's workers from a fork server that has imported the engine and
    the registered domain modules, instead of Dask's default of a fresh interpreter per
    worker that imports them all again (about a second each; docs/scaling.md). Where the
    user configured another method, or fork servers are missing, it changes nothing."""
    import contextlib
    import multiprocessing
    import dask
    modules = _forkserver_modules()
    if modules is None:
        return contextlib.nullcontext()
    from distributed.utils import get_mp_context
    config = dask.config.set({_METHOD_KEY: "forkserver"})
    get_mp_context()  # Dask sets its own preload list once; ours replaces it after that
    multiprocessing.get_context("forkserver").set_forkserver_preload(modules)
    return config


def _sees(path: str, size: int) -> bool:
    return os.path.isfile(path) and os.path.getsize(path) == size


def shared_filesystem(client, probe: str) -> bool:
    """Whether every worker of ``client`` sees ``probe`` at its absolute path, same size."""
    path = os.path.abspath(probe)
    answers = client.run(_sees, path, os.path.getsize(path))
    return bool(answers) and all(answers.values())


def dask_outcomes(tasks, client, window: int | None = None):
    """Run ``tasks`` (an iterable, consumed as the cluster takes them) on the Dask cluster
    behind ``client``; yield outcomes as they complete. At most ``window`` tasks are in
    flight (default: twice the workers, at least 4), so inputs sent by value are read and
    held only a few at a time; such a task is scattered to the cluster first."""
    import distributed
    if window is None:
        workers = len(client.scheduler_info().get("workers", {}))
        window = max(4, 2 * workers)
    tasks = iter(tasks)
    running = distributed.as_completed()
    submitted = []

    def submit() -> bool:
        t = next(tasks, None)
        if t is None:
            return False
        arg = client.scatter(t) if t.data is not None else t
        future = client.submit(batch.run_task, arg, pure=False, key=f"ernest-{t.name}-{id(t)}")
        submitted.append(future)
        running.add(future)
        return True
    try:
        for _ in range(window):
            if not submit():
                break
        for future in running:
            yield future.result()
            submit()
    finally:
        client.cancel(submitted)


# ---------------------------------------------------------------------------- progress

class Progress:
    """A tqdm bar on stderr when it is a terminal, else one plain line per input."""

    def __init__(self, total: int, done: int = 0):
        self.total, self.count = total, done
        self.bar = progress_bar(total, "input", initial=done)

    def update(self, row: dict) -> None:
        self.count += 1
        what = row["status"] if not row.get("error") else f"error: {row['error']}"
        if self.bar is not None:
            self.bar.set_postfix_str(os.path.basename(row["input"])[:30], refresh=False)
            self.bar.update(1)
            if row.get("error"):
                self.bar.write(row["error"], file=sys.stderr)
        else:
            details = ""
            if not row.get("error"):
                details = f", {row['clusters']} clusters"
                if row.get("assemblies") != "":
                    details += f", {row['assemblies']} assemblies"
                if row.get("alpha") != "":
                    details += f", alpha {row['alpha']:.4g}"
            print(f"[{self.count}/{self.total}] {row['input']}: {what}{details} "
                  f"({row.get('seconds', 0):.2f} s)", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ---------------------------------------------------------------------------- the batch

def _tasks(settings: BatchSettings, kb, pending: list, by_value: bool) -> list:
    kb_text = None
    if os.path.isfile(settings.kb):  # a KB file travels by value, a bundled KB by name
        from .textfiles import read_text
        kb_text = read_text(settings.kb, "knowledge base")
    options = tuple(sorted(settings.options.items()))
    for path, name in pending:  # made lazily: an input by value is read when it is sent
        data = None
        if by_value and os.path.isfile(path):  # never read a FIFO or device whole
            with open(path, "rb") as fh:
                data = fh.read()
        where = os.path.abspath(path) if settings.scheduler and not by_value else path
        yield batch.Task(settings.kb, path, name, where, data, kb_text,
                         tuple(settings.modules), options, settings.html, settings.threads)


def run_batch(settings: BatchSettings, kb) -> int:
    """The batch of ``settings``: returns the exit status (module docstring)."""
    names, rows, pending = _plan(settings, kb)
    started = time.perf_counter()
    client = None
    by_value = settings.inputs_by == "value"
    if settings.scheduler:
        client = dask_client(settings.scheduler, settings.jobs)
        if settings.inputs_by == "auto" and pending and settings.scheduler != "local":
            by_value = not shared_filesystem(client, pending[0][0])
    tasks = _tasks(settings, kb, pending, by_value)
    progress = Progress(len(names), len(rows))
    memory: dict[int, float] = {}
    order = {name: k for k, name in enumerate(names)}

    def table_rows():
        return [rows[n] for n in sorted(rows, key=order.get)]
    try:
        outcomes = dask_outcomes(tasks, client) if client is not None else \
            local_outcomes(tasks, settings.jobs)
        _collect(settings, outcomes, rows, memory, progress, table_rows)
    finally:
        progress.close()
        if rows:
            batch.write_table(settings.out, table_rows())
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None and settings.scheduler == "local":
                cluster.close()
    final = table_rows()
    if settings.html:
        from .htmlreport import write_index
        write_index(settings.out, final, names=[n for n in sorted(rows, key=order.get)],
                    columns=batch.COLUMNS, kb=kb)
    return _summary(settings, final, memory, time.perf_counter() - started)


def _plan(settings: BatchSettings, kb):
    """The inputs' result names, the rows of those already complete (``--resume``) and
    the ``(path, name)`` pairs left to analyse."""
    from .cliutil import out_dir
    inputs = batch.find_inputs(settings.inputs, batch.accepts_of(kb))
    if not inputs:
        raise UsageError("no inputs: " + " ".join(settings.inputs))
    out_dir(settings.out)
    batch.remove_stale(settings.out)
    names = batch.result_names(inputs)
    rows: dict[str, dict] = {}
    pending = []
    for path, name in zip(inputs, names):
        if settings.resume and batch.complete(settings.out, name):
            rows[name] = dict(batch.stored_row(settings.out, name), resumed=True)
            if settings.html:
                batch.add_report(kb, settings.out, name)
        else:
            pending.append((path, name))
    return names, rows, pending


def _collect(settings: BatchSettings, outcomes, rows, memory, progress, table_rows) -> None:
    """Store each outcome as it comes, with its row, progress and JSON line; the table is
    rewritten at most once a second (and at the end, by the caller)."""
    from .cliutil import json_line
    last_table = time.monotonic()
    for outcome in outcomes:
        row = outcome.row
        if not row.get("error"):
            try:
                batch.store_result(settings.out, outcome)
            except (OSError, batch.ErnestError) as exc:
                row = {**row, "status": "error", "error": " ".join(str(exc).split())}
        rows[outcome.name] = row
        memory[outcome.pid] = max(memory.get(outcome.pid, 0.0), outcome.peak_mb)
        progress.update(row)
        if settings.json:
            sys.stdout.write(json_line({"name": outcome.name, **{c: row.get(c, "") for c in batch.COLUMNS}})
                             + "\n")
            sys.stdout.flush()
        if time.monotonic() - last_table > 1.0:
            batch.write_table(settings.out, table_rows(), parquet=False)
            last_table = time.monotonic()


def _summary(settings: BatchSettings, final: list, memory: dict, seconds: float) -> int:
    """Print the batch's last line (or JSON object); return its exit status."""
    from .cliutil import json_line
    failed = sum(1 for r in final if r["status"] == "error")
    status = 0 if failed == 0 else (2 if failed == len(final) else 1)
    if settings.json:
        sys.stdout.write(json_line({"batch": {
            "inputs": len(final), "ok": sum(r["status"] == "ok" for r in final),
            "none": sum(r["status"] == "none" for r in final), "errors": failed,
            "resumed": sum(bool(r.get("resumed")) for r in final),
            "seconds": round(seconds, 3),
            "peak_mb_per_worker": sorted(memory.values()), "out": settings.out,
            "exit": status}}) + "\n")
    else:
        print(f"{len(final) - failed} of {len(final)} inputs analysed, {failed} failed; "
              f"table {os.path.join(settings.out, 'results.csv')}", file=sys.stderr)
    return status
