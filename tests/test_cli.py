"""The `afcjax` console script: usage errors exit 2, --version and --help exit 0 (in-process)."""
import importlib
from importlib.metadata import version

import pytest

from afcjax import cli


def test_no_command_is_a_usage_error(capsys):
    assert cli.main([]) == 2
    assert "usage: afcjax COMMAND" in capsys.readouterr().err


def test_version_and_help(capsys):
    assert cli.main(["--version"]) == 0 and capsys.readouterr().out.strip() == f"afcjax {version('afcjax')}"
    assert cli.main(["--help"]) == 0 and "docs/PARAMETERS.md" in capsys.readouterr().out
    assert cli.main(["sweeep"]) == 2 and "unknown command 'sweeep'" in capsys.readouterr().err


def test_list_params_prints_the_reference(capsys):
    assert cli.main(["sweep", "--list-params"]) == 0
    assert "| gains.c_sky | N s/m |" in capsys.readouterr().out


def test_summary_tables_fit_the_terminal(monkeypatch):
    """A 4-controller summary 278 characters wide prints turned (one column per controller) within
    $COLUMNS; a long, wide table wraps into blocks; a narrow one prints as is."""
    import numpy as np
    import pandas as pd

    from afcjax.files import io

    monkeypatch.setenv("COLUMNS", "100")
    cols = {f"metric_{i}_worst": np.linspace(0.1, 1.0, 4) * (i + 1) for i in range(16)}
    summary = pd.DataFrame({"controller": ["passive", "pd", "hook", "afc"], **cols})
    assert len(summary.to_string(index=False).splitlines()[0]) > 250
    text = io.terminal_table(summary, "controller")
    lines = text.splitlines()
    assert max(map(len, lines)) <= 100 and lines[0].split() == ["controller", "passive", "pd", "hook", "afc"]
    assert len(lines) == 1 + 16 and lines[1].split()[0] == "metric_0_worst"
    long = pd.concat([summary] * 5, ignore_index=True)  # 20 rows: wrapped, not turned
    assert max(map(len, io.terminal_table(long, "controller").splitlines())) <= 100
    counts = summary.iloc[:, :12].assign(scenarios=1_234_567.0)
    assert "1234567" in io.terminal_table(counts, "controller")  # a count keeps all its digits
    narrow = summary.iloc[:, :3]
    assert io.terminal_table(narrow, "controller") == narrow.to_string(index=False)


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_command_shares_one_convention(name, capsys):
    """-V/--version, -q or -v (not both, exit 2), and a --help that ends with the file reference and
    the exit codes, the same words for every command."""
    command = importlib.import_module(cli.COMMANDS[name][0]).main
    with pytest.raises(SystemExit) as e:
        command(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"afcjax {version('afcjax')}"
    with pytest.raises(SystemExit) as e:
        command(["--help"])
    raw = capsys.readouterr().out
    text = " ".join(raw.split())
    assert e.value.code == 0 and f"afcjax {name}" in text
    assert text.endswith(" ".join(f"{cli.REFERENCE} {cli.EXIT_CODES}".split()))
    # the file reference and the exit codes are paragraphs of their own (cli.Paragraphs)
    paragraphs = [" ".join(p.split()) for p in raw.split("\n\n")]
    assert paragraphs[-2:] == [" ".join(cli.REFERENCE.split()), " ".join(cli.EXIT_CODES.split())], paragraphs[-2:]
    assert "-q, --quiet" in text and "-v, --verbose" in text
    with pytest.raises(SystemExit) as e:
        command(["-q", "-v"])
    assert e.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_a_description_is_the_docstring_without_its_command():
    assert cli.summary("`python -m afcjax.x FILE` (`afcjax x`): draws it.\n\nMore.") == "Draws it."
    assert cli.summary("`python -m afcjax.paper`: the paper's figures.") == "The paper's figures."
    assert cli.summary("No command here.\n\nMore.") == "No command here."


def test_a_closed_pipe_ends_the_command_quietly(tmp_path):
    """`afcjax figures --list | head -1`: exit 141 and no traceback once the reader has gone; a
    broken pipe that is not stdout's is raised."""
    import subprocess
    import sys

    code = ("import sys; from afcjax import cli\n"
            "def main():\n    for _ in range(100000): print('x' * 100)\n"
            "cli.run(main)\n")
    r = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    r.stdout.read(10)
    r.stdout.close()  # the reader goes, as head does
    assert r.wait(timeout=60) == 141 and b"Traceback" not in r.stderr.read()

    def broken():
        raise BrokenPipeError("a socket")
    with pytest.raises(BrokenPipeError):  # pytest's captured stdout is open: not the reader's pipe
        cli.quietly(broken)


def test_figures_refuses_a_folder_without_figures(tmp_path, capsys):
    from afcjax import figures

    assert figures.main(["--root", str(tmp_path), "--list"]) == 2
    assert "no figures under" in capsys.readouterr().err
    assert figures.main(["--only", "no such command", "--list"]) == 2
    err = capsys.readouterr().err
    assert "matches no command" in err and "python -m afcjax.sweep sweeps/payload.yaml" in err
