"""benchmarks/flat_many.py: the flat probes of many and large assemblies (issue 11, item 5)."""
import io
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "benchmarks"))

import flat_many  # noqa: E402


def test_problems_become_cause_kinds():
    k = flat_many._kind
    assert k("RNUT2 (RNUT, 100% visible) has no region") == "no region: RNUT"
    assert k("BOLT1 (BOLT) labeled RNUT") == "BOLT labeled RNUT"
    assert k("BOLT3 (red BOLT) coloured blue") == "BOLT wrong colour"
    assert k("BAR1 (bar of 7 holes) seen with 5 holes") == "bar with a wrong hole count"
    assert k("RING1 and RING2 merged into one region") == "parts merged"
    assert k("the assembly's regions lie in 2 clusters") == "assembly in several clusters"


def test_probe_scenes_and_totals():
    plans = flat_many.scene_plans("multi", 24)
    assert len(plans) == 8 and plans == flat_many.scene_plans("multi", 24)
    assert len(flat_many.scene_plans("9", 60)) == 1
    out = io.StringIO()
    totals, causes = flat_many.run("multi", range(24, 25), ("corrected", "real"), causes=True, out=out)
    assert totals["corrected"] == [8, 8]            # the truth regions: every assembly
    ok, n = totals["real"]
    assert n == 8 and 6 <= ok <= 8
    assert sum(causes.values()) == n - ok
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("24 corrected 8/8") and lines[1].startswith(f"24 real {ok}/8")


def test_bad_mode_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        flat_many.main(["many", "0", "1"])
    assert e.value.code == 2 and "mode must be" in capsys.readouterr().err
