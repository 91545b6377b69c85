"""Batches of ``ernest analyze``: inputs of folders, one result folder each, the table,
failed inputs, --resume, the local pool and Dask giving the same files byte for byte."""
import csv
import filecmp
import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from ernest import batch
from ernest.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "baufix" / "scenes"
#: the two quickest example scenes (0.1-0.3 s each)
QUICK = ("fig3-18.png", "figB-6.png")


def _folder(tmp_path, *extra):
    src = tmp_path / "in"
    src.mkdir()
    for name in QUICK[:1] + extra:
        shutil.copy(SCENES / name, src / name)
    return src


def _table(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _tree(folder):
    """Every file below ``folder`` but the batch's time-dependent ones (the table and the
    index hold the seconds)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.is_file() and p.name not in ("results.csv", "results.parquet", "index.html",
                                                       batch.TIMINGS))


def _same_files(a, b):
    names = _tree(a)
    assert names == _tree(b)
    _, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    assert mismatch == [] and errors == []


def test_a_corrupt_image_and_a_text_file_are_recorded_the_valid_image_is_analysed(tmp_path, capsys):
    src = _folder(tmp_path)
    (src / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(200)))
    (src / "notes.txt").write_text("not an image\n")
    shutil.copy(SCENES / "fig3-18.truth.json", src / "fig3-18.truth.json")  # a side file: left out
    out = tmp_path / "out"
    assert main(["analyze", str(src), "--kb", "baufix", "--out", str(out), "--jobs", "1"]) == 1
    err = capsys.readouterr().err
    assert "1 of 3 inputs analysed, 2 failed" in err
    assert sorted(line.split("] ")[0] for line in err.splitlines() if line.startswith("[")) == \
        ["[1/3", "[2/3", "[3/3"]                       # not a terminal: a plain line per input
    rows = {Path(r["input"]).name: r for r in _table(out)}
    assert sorted(rows) == ["broken.png", "fig3-18.png", "notes.txt"]
    for bad in ("broken.png", "notes.txt"):
        assert rows[bad]["status"] == "error"
        assert rows[bad]["error"].startswith(str(src / bad) + ": ") and "\n" not in rows[bad]["error"]
    good = rows["fig3-18.png"]
    assert (good["status"], good["clusters"], good["assemblies"], good["alpha"], good["error"]) == \
        ("ok", "1", "1", "1.0", "")
    assert float(good["seconds"]) > 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["fig3-18.png"]
    result = json.loads((out / "fig3-18.png" / "result.json").read_text())
    assert result["input"] == str(src / "fig3-18.png")
    assert "seconds" not in json.dumps(result)            # time lives in timings.json only
    assert result["files"] == sorted(result["files"]) and "annotated.png" in result["files"]
    assert all((out / "fig3-18.png" / f).is_file() for f in result["files"])
    timings = json.loads((out / "fig3-18.png" / batch.TIMINGS).read_text())
    assert timings["wall_seconds"] > 0 and "seconds" in timings


def test_no_input_succeeding_is_exit_2_and_json_lines_give_every_input(tmp_path, capsys):
    (tmp_path / "a.txt").write_text("x")
    (tmp_path / "b.txt").write_text("y")
    out = tmp_path / "out"
    assert main(["analyze", str(tmp_path / "*.txt"), "--kb", "baufix", "--out", str(out),
                 "--json", "--jobs", "1"]) == 2
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    import jsonschema
    schema = json.loads((ROOT / "docs" / "schemas" / "cli-analyze-batch.json").read_text())
    for line in lines:
        jsonschema.validate(line, schema)
    assert [x.get("status") for x in lines[:-1]] == ["error", "error"]
    assert lines[-1]["batch"]["errors"] == 2 and lines[-1]["batch"]["exit"] == 2
    assert all(x["version"] == 1 for x in lines)


def test_resume_skips_complete_results_and_redoes_the_rest(tmp_path, capsys):
    src = _folder(tmp_path, QUICK[1])
    out = tmp_path / "out"
    argv = ["analyze", str(src), "--kb", "baufix", "--out", str(out), "--jobs", "1"]
    assert main(argv) == 0
    first = {n: (out / n / "result.json").read_bytes() for n in QUICK}
    # a killed run: one result missing, a half-written folder left behind
    shutil.rmtree(out / QUICK[1])
    (out / f"{batch.TMP_PREFIX}{QUICK[1]}.999").mkdir()
    (out / f"{batch.TMP_PREFIX}{QUICK[1]}.999" / "result.json").write_text("{")
    marker = out / QUICK[0] / "kept"
    marker.write_text("kept")
    capsys.readouterr()
    assert main(argv + ["--resume", "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [x["input"] for x in lines[:-1]] == [str(src / QUICK[1])]     # only the missing one ran
    assert lines[-1]["batch"]["resumed"] == 1
    assert marker.read_text() == "kept"                                # the complete one untouched
    assert {n: (out / n / "result.json").read_bytes() for n in QUICK} == first
    assert not [p for p in out.iterdir() if p.name.startswith(batch.TMP_PREFIX)]
    assert [r["status"] for r in _table(out)] == ["ok", "ok"]
    import jsonschema
    schema = json.loads((ROOT / "docs" / "schemas" / "cli-analyze-batch.json").read_text())
    for line in lines:
        jsonschema.validate(line, schema)
    if batch.pyarrow_available():
        import pyarrow.parquet as pq
        table = pq.read_table(out / "results.parquet").to_pylist()
        assert [(r["input"], r["status"], r["clusters"]) for r in table] == \
            [(str(src / n), "ok", 1) for n in QUICK]
    # without --resume, results are replaced (through a temporary folder)
    assert main(argv) == 0 and not marker.exists()
    # --resume --html adds the reports of complete results without analysing again
    before = {n: (out / n / "result.json").stat().st_mtime_ns for n in QUICK}
    assert main(argv + ["--resume", "--html"]) == 0
    assert all((out / n / "report.html").is_file() for n in QUICK) and (out / "index.html").is_file()
    assert {n: (out / n / "result.json").stat().st_mtime_ns for n in QUICK} == before


def test_a_result_name_that_is_a_file_is_not_replaced(tmp_path, capsys):
    src = _folder(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / QUICK[0]).write_text("mine")
    assert main(["analyze", str(src), "--kb", "baufix", "--out", str(out), "--jobs", "1"]) == 2
    assert (out / QUICK[0]).read_text() == "mine"
    assert "not a directory" in _table(out)[0]["error"]


def test_inputs_by_value_give_the_same_result_as_by_path(tmp_path):
    path = str(SCENES / QUICK[0])
    by_path = batch.run_task(batch.Task("baufix", path, "x"))
    by_value = batch.run_task(batch.Task("baufix", path, "x", path="/nowhere/" + QUICK[0],
                                         data=Path(path).read_bytes()))
    assert by_path.row["error"] == "" and by_path.files.keys() == by_value.files.keys()
    times = [json.loads(o.files.pop(batch.TIMINGS)) for o in (by_path, by_value)]  # they differ
    assert set(times[0]) == set(times[1]) and times[0]["wall_seconds"] > 0
    assert by_path.files == by_value.files
    failed = batch.run_task(batch.Task("baufix", "notes.txt", "n", data=b"text"))
    assert failed.row["error"].startswith("notes.txt: ") and "/tmp" not in failed.row["error"]


def test_result_names_are_unique_and_folders_skip_side_files(tmp_path):
    assert batch.result_names(["a/x.png", "a/b/x.png", "a/b_x.png"]) == ["x.png", "b_x.png", "b_x.png~2"]
    from ernest import load_kb
    accepts = batch.accepts_of(load_kb("baufix"))
    names = [Path(p).name for p in batch.find_inputs([str(ROOT / "examples" / "baufix")], accepts)]
    assert names == ["photo-01.png", "scene-01.png"]


def test_the_local_pool_and_a_dask_local_cluster_write_identical_files(tmp_path, capsys):
    pytest.importorskip("distributed")
    src = _folder(tmp_path, QUICK[1])
    runs = {}
    # Dask with the inputs sent by value (scattered), the pools by path
    for how in (["--jobs", "1"], ["--jobs", "2"], ["--dask", "local", "--jobs", "2", "--inputs-by", "value"]):
        out = tmp_path / "-".join(how)
        assert main(["analyze", str(src), "--kb", "baufix", "--out", str(out), *how]) == 0, \
            capsys.readouterr().err
        runs[" ".join(how)] = out
    one, *others = runs.values()
    for other in others:
        _same_files(one, other)
    assert len(_tree(one)) > 10


def test_without_dask_the_scheduler_option_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    src = _folder(tmp_path)
    assert main(["analyze", str(src), "--kb", "baufix", "--out", str(tmp_path / "o"),
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'ernest[dask]'" in err[0]


def test_a_batch_needs_out(capsys):
    assert main(["analyze", str(SCENES / QUICK[0]), str(SCENES / QUICK[1]), "--kb", "baufix"]) == 2
    assert "--out" in capsys.readouterr().err


def test_html_reports_are_self_contained_and_show_dot_text_without_svg(tmp_path, capsys):
    import re
    from ernest import load_kb
    from ernest.htmlreport import input_report
    out = tmp_path / "out"
    assert main(["analyze", str(SCENES / QUICK[0]), "--kb", "baufix", "--out", str(out), "--html"]) == 0
    page = (out / "report.html").read_text()
    assert not re.search(r'(src|href)="(?!data:|#)', page)
    assert page.count("data:image/svg+xml;base64,") >= 2 and "data:image/png;base64," in page
    assert "plan of c0_a0" in page and "degree of assemblage" in page and "<script>" in page
    for svg in out.glob("*.svg"):     # as if graphviz's dot had been missing
        svg.unlink()
    result = json.loads((out / "result.json").read_text())
    result["files"] = [Path(f).name for f in result["files"]]
    page = input_report(load_kb("baufix"), result, str(out))
    assert "data:image/svg+xml" not in page and "was not installed" in page
    assert "digraph" in page or "graph " in page


def test_the_row_gives_mean_alpha_and_mean_difficulty_where_clusters_have_them():
    summary = {"input": "x.png", "interpreted": True, "assemblies": 2,
               "clusters": [{"alpha": 1.0, "difficulty": {"D": 0.3}},
                            {"alpha": 0.5, "difficulty": {"x": {}, "rules": [], "D": 0.5}},
                            {"alpha": 0.0}]}
    row = batch.row_of(summary, {"wall_seconds": 1.25})
    assert (row["status"], row["clusters"], row["assemblies"], row["alpha"], row["D"],
            row["seconds"]) == ("ok", 3, 2, 0.5, 0.4, 1.25)
    row = batch.row_of({"input": "t", "datasets": [{}, {}], "interpreted": False})
    assert (row["status"], row["clusters"], row["assemblies"], row["alpha"], row["D"]) == \
        ("none", 2, "", "", "")


def test_a_kb_without_batch_hooks_gives_the_same_files_on_every_run(tmp_path, capsys):
    scene = str(ROOT / "examples" / "furniture" / "two-tables.yaml")
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        assert main(["analyze", scene, "--kb", "furniture", "--out", str(out), "--jobs", "1",
                     "--html"]) == 0
    _same_files(*outs)                                    # report.html included
    page = (outs[0] / "two-tables.yaml" / "report.html").read_text()
    assert 'id="picture"' in page and "data:image/png;base64," in page  # the scene drawing
    result = (outs[0] / "two-tables.yaml" / "result.json").read_text()
    assert str(tmp_path) not in result and "ernest-job-" not in result   # no private paths
    row = _table(outs[0])[0]
    assert (row["status"], row["clusters"], row["alpha"], row["D"]) == ("ok", "1", "", "")


def test_dask_tasks_go_in_a_window_and_the_workers_see_the_shared_filesystem(tmp_path):
    distributed = pytest.importorskip("distributed")
    from ernest import batchrun
    paths = [str(SCENES / n) for n in QUICK] + [str(tmp_path / "notes.txt")]
    (tmp_path / "notes.txt").write_text("text")
    tasks = [batch.Task("baufix", p, f"t{k}") for k, p in enumerate(paths)]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert batchrun.shared_filesystem(client, paths[0])
        outcomes = list(batchrun.dask_outcomes(iter(tasks), client, window=1))
    assert sorted(o.name for o in outcomes) == ["t0", "t1", "t2"]
    errors = {o.name: o.row["error"] for o in outcomes}
    assert errors["t0"] == errors["t1"] == "" and errors["t2"].startswith(paths[2] + ": ")
    assert not batchrun._sees(paths[0], 1)


def test_threads_limit_the_workers_image_library_and_leave_results_alone(tmp_path, monkeypatch):
    import cv2
    from ernest import batchrun
    before = cv2.getNumThreads()
    seen = []
    real = batch.run_task
    monkeypatch.setattr(batch, "run_task", lambda t: (seen.append(t.threads), real(t))[1])
    try:
        src = _folder(tmp_path)
        main(["analyze", str(src), "--kb", "baufix", "--out", str(tmp_path / "a"), "--jobs", "1",
              "--threads", "1"])
        assert seen == [1] and cv2.getNumThreads() == 1
        cv2.setNumThreads(before)
        main(["analyze", str(src), "--kb", "baufix", "--out", str(tmp_path / "b"), "--jobs", "1"])
        assert seen[-1] == max(1, (os.cpu_count() or 1))  # the default: the CPU count / --jobs
        _same_files(tmp_path / "a", tmp_path / "b")
        settings = batchrun.BatchSettings(kb="baufix", inputs=[str(src)], out=str(tmp_path / "c"))
        assert settings.threads == 0          # the API's default leaves the library alone
    finally:
        cv2.setNumThreads(before)


def test_our_local_cluster_workers_run_without_the_statistical_profiler():
    pytest.importorskip("distributed")
    import dask
    from ernest import batchrun
    client = batchrun.dask_client("local", 1)
    try:
        seen = client.run(lambda: (dask.config.get("distributed.worker.profile.enabled"),
                                   dask.config.get("distributed.admin.tick.interval")))
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert list(seen.values()) == [(False, "200ms")]
