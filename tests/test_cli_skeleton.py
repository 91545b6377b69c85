import re
import subprocess
import sys

from ernest.cli import build_parser, main


def test_help_lists_every_command(capsys):
    try:
        main(["--help"])
    except SystemExit as exc:
        assert exc.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: ernest")
    for name in ("kb", "parse-tokens", "analyze", "plan", "match", "stereo", "db",
                 "learn-grammar", "render", "segment"):
        assert f"\n    {name}" in out, name


def test_unknown_command_is_one_line_exit_2(capsys):
    assert main(["no-such-command"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ernest: argument COMMAND: invalid choice")
    assert "'no-such-command'" in err[0] and captured.out == ""


def test_group_without_subcommand_prints_its_help(capsys):
    assert main(["kb"]) == 2
    out = capsys.readouterr().out
    assert "usage: ernest kb" in out and "from-grammar" in out


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "ernest", "kb", "list"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    names = [line.split("\t")[0] for line in out.stdout.splitlines()]
    assert {"baufix", "furniture", "room"} <= set(names) and out.stderr == ""


def test_help_loads_no_heavy_module():
    # the whole parser: the engine's commands and every command module found
    code = ("import sys; from ernest.cli import build_parser; build_parser(); "
            "print(sorted(m for m in ('numpy', 'scipy', 'networkx', 'cv2', 'matplotlib', "
            "'lark', 'jsonschema', 'jinja2', 'tqdm', 'dask', 'yaml', 'mitsuba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_internal_errors_are_one_line_exit_3(capsys, monkeypatch):
    import ernest.commands as commands

    def broken(args):
        raise ValueError("a bug\nover two lines")
    monkeypatch.setattr(commands, "_kb_list", broken)
    assert main(["kb", "list"]) == 3
    assert capsys.readouterr().err == "ernest: internal error: ValueError: a bug over two lines\n"


def test_interrupt_is_exit_130(capsys, monkeypatch):
    import ernest.commands as commands

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(commands, "_kb_list", interrupted)
    assert main(["kb", "list"]) == 130
    assert capsys.readouterr().err == "ernest: interrupted\n"


def test_old_spellings_are_hidden_from_help():
    parser = build_parser()
    text = []

    def walk(p):
        if p.prog.endswith("render-photo"):  # baufix_kb/commands/photo.py: its owner's to rename
            return
        text.append(p.format_help())
        for action in p._actions:
            for sub in getattr(action, "choices", None) or {}:
                if isinstance(action.choices, dict):
                    walk(action.choices[sub])
    walk(parser)
    helps = "\n".join(text)
    for old in ("--output", "--time-budget", "--top", "--threshold", "--dot ",
                "--instances-dot"):
        assert old not in helps, old
    assert "--max-seconds" in helps and "--limit" in helps and "--max-distance" in helps


def test_every_output_option_is_o_out(capsys):
    for argv in (["analyze"], ["parse-tokens"], ["kb", "from-grammar"], ["kb", "to-grammar"],
                 ["plan", "graph"], ["plan", "andor"], ["learn-grammar"], ["render"],
                 ["segment"]):
        try:
            main(argv + ["--help"])
        except SystemExit as exc:
            assert exc.code == 0
        out = capsys.readouterr().out
        assert re.search(r"-o \S+, --out \S+", out), argv
