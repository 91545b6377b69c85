"""A long fuzz run of the ``ernest`` command line: hostile inputs, each in its own process
with a timeout and a memory limit; prints counts.

    python benchmarks/fuzz.py [--cases 3000] [--timeout 30] [--memory-mib 4096] [--seed 0]
    python benchmarks/fuzz.py --case graph:17       # rebuild one case and print its command

Cases come from ``tests/fuzz_inputs.py`` (mutated knowledge bases, expressions, grammars,
plans, regions.json, graph JSON, truth.json, scene files, images, model databases, special
files, option values), spread evenly over the families. Each runs ``ernest.cli.main`` in a
forked child (the modules are imported once, in the parent, so a case costs its own work,
not Python's start-up) under ``resource.setrlimit(RLIMIT_AS)``, with stdout and stderr
going to files; a child still running at the timeout is killed and counted as a hang.

Printed: total, by exit status, internal errors (exit 3), other statuses, hangs, deaths by
signal, failing runs whose stderr is not exactly one line, peak RSS over all children, and
for every distinct failure one reproducer command line.
"""
from __future__ import annotations

import argparse
import collections
import os
import re
import resource
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from fuzz_inputs import FAMILIES, make_case  # noqa: E402


def _preload():
    """Import what the commands import, once, so forked children start warm."""
    from ernest.cli import build_parser, main
    build_parser()
    import baufix_kb.detect  # noqa: F401
    import baufix_kb.modeldb  # noqa: F401
    import baufix_kb.vision.segment  # noqa: F401
    import baufix_kb.vision.render  # noqa: F401
    import furniture_kb.functions  # noqa: F401
    import furniture_kb.drawing  # noqa: F401
    import matplotlib.pyplot  # noqa: F401
    return main


def run_case(main, argv, work: Path, timeout: float, memory: int):
    """(status or None, stderr text, seconds, max RSS in KiB, signal or None)."""
    out, err = work / "stdout.txt", work / "stderr.txt"
    sys.stdout.flush()
    sys.stderr.flush()
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:  # the child: never return from here
        status = 99
        try:
            resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
            os.setsid()
            for fd, path in ((1, out), (2, err)):
                f = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                os.dup2(f, fd)
                os.close(f)
            os.chdir(work)
            try:
                status = main(argv)
            except SystemExit as exc:
                status = exc.code if isinstance(exc.code, int) else 98
            sys.stdout.flush()
            sys.stderr.flush()
        except BaseException as exc:  # noqa: BLE001 - report, then exit
            try:
                os.write(2, f"fuzz harness: {type(exc).__name__}: {exc}\n".encode())
            except Exception:
                pass
            status = 97
        os._exit(status if isinstance(status, int) and 0 <= status < 256 else 96)
    hung = False
    while True:
        wpid, wstatus, usage = os.wait4(pid, os.WNOHANG)
        if wpid:
            break
        if time.monotonic() - start > timeout:
            hung = True
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            wpid, wstatus, usage = os.wait4(pid, 0)
            break
        time.sleep(0.005)
    seconds = time.monotonic() - start
    try:
        text = err.read_bytes()[:20000].decode("utf-8", "replace")
    except OSError:
        text = ""
    sig = os.WTERMSIG(wstatus) if os.WIFSIGNALED(wstatus) and not hung else None
    status = os.WEXITSTATUS(wstatus) if os.WIFEXITED(wstatus) else None
    return (None if hung else status), text, seconds, usage.ru_maxrss, sig


LOCATED = re.compile(r"^ernest: \S.*?(:\d+(:\d+)?)?: .+$")


def classify(argv, status, stderr: str, sig) -> str | None:
    """None if the run is as it should be, else what is wrong: a hang, a signal, an internal
    error, another exit status than 0/1/2, a traceback, a warning, or a failing run whose
    stderr is not one line (exit 2: exactly one; exit 1: at most one; ``kb check`` may list
    several problems, each a ``file:line:col: message`` line)."""
    if sig is not None:
        return f"killed by signal {sig}"
    if status is None:
        return "hang"
    if status == 3 or "internal error" in stderr:
        return "internal error"
    if status not in (0, 1, 2):
        return f"exit status {status}"
    if "Traceback" in stderr:
        return "traceback"
    if "Warning" in stderr or "warning:" in stderr:
        return "warning on stderr"
    lines = stderr.splitlines()
    if argv[:2] == ["kb", "check"] and status == 2 and lines:
        return None if all(LOCATED.match(x) for x in lines) else "stderr not one line"
    if status == 2 and len(lines) != 1 or status == 1 and len(lines) > 1:
        return "stderr not one line"
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=3000)
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds per case")
    ap.add_argument("--memory-mib", type=int, default=4096, help="address-space limit per case")
    ap.add_argument("--seed", type=int, default=0, help="first seed of each family")
    ap.add_argument("--families", default=",".join(FAMILIES))
    ap.add_argument("--case", help="FAMILY:SEED: write that case's files and print its command")
    ap.add_argument("--keep", help="directory to keep the files of failing cases in")
    args = ap.parse_args(argv)
    if args.case:
        family, seed = args.case.split(":")
        work = Path(tempfile.mkdtemp(prefix=f"fuzz-{family}-{seed}-"))
        case = make_case(family, int(seed), work)
        print(f"cd {work} && {case.command_line()}")
        return 0
    families = args.families.split(",")
    runner = _preload()
    memory = args.memory_mib * 1024 * 1024
    by_status = collections.Counter()
    problems = collections.Counter()
    examples: dict[tuple, str] = {}
    peak = (0, "")
    family_peak = collections.Counter()
    slowest = (0.0, "")
    total_seconds = 0.0
    root = Path(tempfile.mkdtemp(prefix="ernest-fuzz-"))
    t0 = time.monotonic()
    try:
        for k in range(args.cases):
            family = families[k % len(families)]
            seed = args.seed + k // len(families)
            work = root / f"{family}-{seed}"
            try:
                case = make_case(family, seed, work)
            except Exception as exc:  # noqa: BLE001 - a broken generator is not an ernest failure
                print(f"generator failed for {family}:{seed}: {type(exc).__name__}: {exc}", file=sys.stderr)
                continue
            status, stderr, seconds, rss, sig = run_case(runner, case.argv, work, args.timeout, memory)
            total_seconds += seconds
            by_status["hang" if status is None and sig is None else
                      f"signal {sig}" if sig is not None else status] += 1
            if rss > peak[0]:
                peak = (rss, f"{family}:{seed}")
            family_peak[family] = max(family_peak[family], rss)
            if seconds > slowest[0]:
                slowest = (seconds, f"{family}:{seed}")
            wrong = classify(case.argv, status, stderr, sig)
            if wrong:
                first = (stderr.strip().splitlines() or [""])[0]
                first = first.split(": ", 1)[-1] if wrong != "hang" else ""
                key = (wrong, case.argv[0], _shape(first))
                problems[wrong] += 1
                if key not in examples:
                    examples[key] = (f"[{family}:{seed}] {wrong}: {first[:160]}\n"
                                     f"    python benchmarks/fuzz.py --case {family}:{seed}   # then run:\n"
                                     f"    {case.command_line()[:300]}")
                if args.keep:
                    shutil.copytree(work, Path(args.keep) / work.name, dirs_exist_ok=True)
            shutil.rmtree(work, ignore_errors=True)
            if (k + 1) % 250 == 0:
                print(f"... {k + 1} cases, {sum(problems.values())} wrong, "
                      f"{time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    total = sum(by_status.values())
    print(f"total cases:          {total}  ({len(families)} families, {time.monotonic() - t0:.0f} s)")
    for key in sorted(by_status, key=str):
        print(f"  exit {key!s:<18} {by_status[key]}")
    print(f"internal errors:      {problems['internal error']}")
    print(f"hangs (> {args.timeout:g} s):       {problems['hang']}")
    print(f"other exit statuses:  {sum(v for k, v in problems.items() if k.startswith('exit status'))}")
    print(f"killed by a signal:   {sum(v for k, v in problems.items() if k.startswith('killed'))}")
    print(f"stderr not one line:  {problems['stderr not one line'] + problems['traceback']}")
    print(f"warnings on stderr:   {problems['warning on stderr']}")
    print(f"peak RSS:             {peak[0] / 1024:.0f} MiB ({peak[1]})")
    print("peak RSS by family:   " + ", ".join(f"{f} {family_peak[f] / 1024:.0f}" for f in families) + " MiB")
    print(f"slowest case:         {slowest[0]:.1f} s ({slowest[1]}); median-free mean {total_seconds / max(total, 1):.2f} s")
    if examples:
        print(f"\n{len(examples)} distinct failures (one reproducer each):")
        for text in examples.values():
            print(text)
    return 1 if problems else 0


def _shape(message: str) -> str:
    """A failure message without its numbers and paths, to group alike failures."""
    message = re.sub(r"/\S+", "PATH", message)
    return re.sub(r"\d+", "N", message)[:80]


if __name__ == "__main__":
    sys.exit(main())
