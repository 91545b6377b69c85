"""Pictures a user looks at: the folded search tree, SVGs next to every DOT file, and
annotated.png."""
import re
import shutil
from pathlib import Path

import pytest

from ernest import api, loads_kb
from ernest.cli import main
from ernest.export import FOLD_ABOVE, search_tree_dot, write_dot
from ernest.grammar import grammar_to_kb, parse_grammar
from ernest.kbload import dump_kb_dict

ROOT = Path(__file__).resolve().parents[1]
FIG44 = str(ROOT / "examples" / "baufix" / "plans" / "fig4-4b.txt")
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")


def ambiguous_result(tokens="a b a b a b"):
    kb = loads_kb(dump_kb_dict(grammar_to_kb(parse_grammar("S -> S S | a | b"))), "g.yaml")
    return api.analyze(kb, api.Dataset.from_tokens(tokens.split()))


def test_big_search_trees_are_folded_keeping_the_solution_path():
    r = ambiguous_result()
    assert r.accepted and r.tree.number_of_nodes() > FOLD_ABOVE
    path = r.solution_path()
    source = search_tree_dot(r).source
    boxes = re.findall(r"^\t+(n\d+) \[label=", source, re.M)
    # every path step is drawn, in runs: single boxes plus "[k steps]" boxes
    runs = [int(k) for k in re.findall(r"\[(\d+) steps\]", source)]
    assert len(boxes) - len(runs) + sum(runs) == len(path)
    assert source.count("peripheries=2") == len(boxes)       # all boxes lie on the path
    # the side subtrees are notes that account for every other node
    folded = sum(int(k) for k in re.findall(r"alternative\(s\), (\d+) node\(s\)", source))
    assert folded + len(path) == r.tree.number_of_nodes()
    assert len(boxes) + source.count("shape=note") < r.tree.number_of_nodes() / 2
    assert 'size="26,15"' in source


def test_small_search_trees_are_drawn_whole():
    r = ambiguous_result("a b")
    assert r.tree.number_of_nodes() <= FOLD_ABOVE
    source = search_tree_dot(r).source
    assert "shape=note" not in source
    assert len(re.findall(r"^\t+(?:n|p)\d+ \[label=", source, re.M)) == r.tree.number_of_nodes()
    unfolded = search_tree_dot(ambiguous_result(), fold=False).source
    assert "shape=note" not in unfolded and "instantiate: S" in unfolded


@needs_dot
def test_folded_tree_fits_a_screen(tmp_path):
    files = write_dot(search_tree_dot(ambiguous_result("a b a b a b a b")), str(tmp_path / "t.dot"))
    svg = Path(files[1]).read_text()
    w, h = (float(x) for x in re.search(r'width="([\d.]+)pt" height="([\d.]+)pt"', svg).groups())
    assert w <= 1872 and h <= 1080


@needs_dot
def test_every_dot_file_gets_an_svg(tmp_path, capsys):
    andor = tmp_path / "andor.dot"
    assert main(["plan", "andor", FIG44, "-o", str(andor), "--json"]) == 0
    assert str(tmp_path / "andor.svg") in capsys.readouterr().out
    mfg = tmp_path / "mfg.dot"
    assert main(["plan", "graph", FIG44, "-o", str(mfg)]) == 0
    kb = tmp_path / "g.yaml"
    (tmp_path / "g.txt").write_text("S -> a S | a\n")
    assert main(["kb", "from-grammar", str(tmp_path / "g.txt"), "-o", str(kb)]) == 0
    assert main(["parse-tokens", "--kb", str(kb), "-o", str(tmp_path / "out"), "a", "a"]) == 0
    for svg in (tmp_path / "andor.svg", tmp_path / "mfg.svg",
                tmp_path / "out" / "search_tree.svg", tmp_path / "out" / "instances.svg"):
        assert svg.read_text().lstrip().startswith(("<?xml", "<svg")), svg


def test_andor_dot_comes_from_the_graphviz_package():
    from baufix_kb.andor import andor_dot
    from baufix_kb.chains import assembly_from_chains
    text = andor_dot(assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]]))
    assert text.startswith("digraph andor {\n\tgraph [rankdir=TB]\n")
    assert "shape=point" in text and "rank=sink" in text
    assert 'n0 [label="BOLT1 < BAR1 < CUBE1, BOLT2 < CUBE1" shape=box]' in text
    assert "n1 -> n3 [label=2]" in text and "n0 -> n1 [arrowhead=none]" in text


def test_annotated_picture_names_regions_and_assemblies():
    pytest.importorskip("cv2")
    import numpy as np
    from baufix_kb.vision.overlay import ASSEMBLY_COLORS, draw_annotated
    square = lambda x, y: [[x, y], [x + 40, y], [x + 40, y + 40], [x, y + 40]]
    regions = {"image": {"width": 320, "height": 200}, "regions": [
        {"id": 1, "label": "BOLT", "center": [40, 40], "polygon": square(20, 20)},
        {"id": 2, "label": "CUBE", "center": [100, 40], "polygon": square(80, 20)},
        {"id": 3, "label": "SOCKET", "center": [250, 150], "polygon": square(230, 130)},
        {"id": 4, "label": "SHADOW", "center": [250, 60], "polygon": square(230, 40)}]}
    tree = {"concept": "ASSEMBLY", "parts": [
        {"concept": "BOLT-PART", "parts": [{"concept": "BOLT", "primitive": "1"}]},
        {"concept": "NUT-PART", "parts": [{"concept": "CUBE", "primitive": "2"}]}]}
    result = {"clusters": [{"index": 0, "alpha": 1.0, "assemblies": [
        {"name": "c0_a0", "regions": [1, 2], "bolts": 1, "tree": tree}]}]}
    out = draw_annotated(None, regions, result)
    assert out.shape[1] == 320 and out.shape[0] > 200           # a legend strip below
    red = np.all(out[:200] == ASSEMBLY_COLORS[0], axis=2)       # the outline, in its color
    ys, xs = np.nonzero(red)
    assert len(xs) > 50 and xs.min() < 25 and xs.max() > 115 and xs.max() < 200
    assert np.any(np.all(out[200:] == ASSEMBLY_COLORS[0], axis=2))  # its legend line
    empty = draw_annotated(None, regions, {"clusters": []})
    assert not np.any(np.all(empty[:200] == ASSEMBLY_COLORS[0], axis=2))


@needs_dot
def test_svgs_drawn_together_are_those_drawn_one_by_one(tmp_path, monkeypatch):
    """One Graphviz process for every SVG of a block gives the files each process of its own
    gives, byte for byte (none is drawn on its own), also where the folder's name looks like
    an option of ``dot``; a graph Graphviz refuses is reported and left out, and the others
    are drawn one by one."""
    from ernest import export
    graphs = [search_tree_dot(ambiguous_result(t)).source for t in ("a b", "a b a")]
    graphs.append("digraph g { a -> b }")  # the second and later graphs of a process are pages
    alone = tmp_path / "alone"
    alone.mkdir()
    for k, g in enumerate(graphs):
        write_dot(g, str(alone / f"g{k}.dot"))
    drawn_alone = []
    draw = export._draw_svg
    monkeypatch.setattr(export, "_draw_svg", lambda *a: drawn_alone.append(a[1]) or draw(*a))
    monkeypatch.chdir(tmp_path)
    for folder, broken in ((Path("-O"), False), (Path("b"), True)):   # "-O/g0.dot": relative
        folder.mkdir()
        with export.svgs_together() as batch:
            listed = [f for k, g in enumerate(graphs) for f in write_dot(g, str(folder / f"g{k}.dot"))]
            if broken:
                listed += write_dot("digraph { a -> }", str(folder / "broken.dot"))
            assert not (folder / "g0.svg").exists()          # drawn when the block ends
        good = [str(folder / f"g{k}.{e}") for k in range(3) for e in ("dot", "svg")]
        assert batch.failed == ({str(folder / "broken.svg")} if broken else set())
        assert batch.kept(listed) == good + ([str(folder / "broken.dot")] if broken else [])
        for k in range(3):
            assert (folder / f"g{k}.svg").read_bytes() == (alone / f"g{k}.svg").read_bytes()
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            Path(f).name for f in batch.kept(listed))
        assert len(drawn_alone) == (4 if broken else 0)


@needs_dot
def test_an_error_inside_the_block_still_draws_what_was_written(tmp_path):
    from ernest.export import svgs_together
    with pytest.raises(RuntimeError):
        with svgs_together():
            write_dot("digraph g { a -> b }", str(tmp_path / "g.dot"))
            raise RuntimeError("the report hook failed")
    assert (tmp_path / "g.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
