"""The `afcjax` console script: usage errors exit 2, --version and --help exit 0 (in-process)."""
from importlib.metadata import version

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
