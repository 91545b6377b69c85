import subprocess
import sys

from ernest.cli import main


def test_help_lists_kb(capsys):
    try:
        main(["--help"])
    except SystemExit as exc:
        assert exc.code == 0
    assert "kb" in capsys.readouterr().out


def test_unknown_command_is_one_line_exit_2(capsys):
    assert main(["no-such-command"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ernest:")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "ernest", "kb", "list", "--json"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
