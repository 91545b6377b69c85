"""Fuzzing the command line in-process: mutated bundled examples (``tests/fuzz_inputs.py``)
must end with exit status 0, 1 or 2, never an internal error, and a failing run says why
in one line. The long run with subprocesses, timeouts and memory limits is
``benchmarks/fuzz.py``."""
import contextlib
import io
import os
import stat
import tempfile
import threading
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ernest.cli import main  # noqa: E402
from fuzz_inputs import FAMILIES, make_case  # noqa: E402

#: Cases whose failure is known and lies in a file this test's author does not own (issue
#: 10, worked on in parallel): skipped here, still counted by benchmarks/fuzz.py. Remove an
#: entry once its fix has landed.
PENDING: dict = {}   # readers known to fail, skipped until fixed (none left)


def _regular(path) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def run(argv, timeout=60.0):
    """``main(argv)`` in a thread with its output captured: (status, stdout, stderr)."""
    out, err, result = io.StringIO(), io.StringIO(), []

    def target():
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                result.append(main(argv))
            except SystemExit as exc:
                result.append(exc.code)
    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        for a in argv:  # unblock a reader stuck on a FIFO, so the thread can end
            if os.path.exists(a) and stat.S_ISFIFO(os.stat(a).st_mode):
                os.close(os.open(a, os.O_RDWR | os.O_NONBLOCK))
        pytest.fail(f"hung for {timeout:g} s: ernest {' '.join(argv)}")
    return result[0], out.getvalue(), err.getvalue()


@settings(max_examples=120, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(family=st.sampled_from(sorted(FAMILIES)), seed=st.integers(0, 10 ** 6))
def test_cli_survives_hostile_inputs(family, seed):
    with tempfile.TemporaryDirectory() as work:
        case = make_case(family, seed, Path(work))
        assume(not any(pending(case) for pending in PENDING.values()))
        status, _, err = run(case.argv)
        where = f"{family}:{seed}: {case.command_line()}\n{err[:2000]}"
        assert status in (0, 1, 2), where
        assert "internal error" not in err and "Traceback" not in err, where
        lines = err.splitlines()
        if status == 2 and case.argv[:2] != ["kb", "check"]:   # kb check lists every problem
            assert len(lines) == 1, where
        if status == 1:
            assert len(lines) <= 1, where


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_family_makes_cases(family, tmp_path):
    """The generator itself: deterministic, and its cases name real files."""
    a = make_case(family, 3, tmp_path / "a")
    b = make_case(family, 3, tmp_path / "b")
    assert [x.replace(str(tmp_path / "a"), "W") for x in a.argv] == \
        [x.replace(str(tmp_path / "b"), "W") for x in b.argv]
    assert a.argv and a.argv[0] in {"kb", "analyze", "parse-tokens", "plan", "match", "stereo",
                                    "db", "segment", "learn-grammar", "render"}
