"""The `afcjax` console script: afcjax sweep FILE | paper | tune FILE | ride | compare | linear | ilc FILE | envelope | fronts | figures."""
from __future__ import annotations

import argparse
import logging
import sys

COMMANDS = {
    "sweep": ("afcjax.sweep", "run a sweep file: robustness maps over scenarios x controllers"),
    "paper": ("afcjax.paper", "reproduce the paper's figures 10-14 (PD vs AFC)"),
    "tune": ("afcjax.tune", "tune gains by gradient descent over a scenario batch"),
    "ride": ("afcjax.ride_report", "ride figures: road PSD, comfort vs road holding, trace, response PSDs"),
    "compare": ("afcjax.compare", "tuned against tuned: each tune file's gains on the shared batch"),
    "linear": ("afcjax.reports.linear_report", "linear analysis: modes, frequency responses, Bode and pole figures, band"),
    "ilc": ("afcjax.ilc", "learning over trials (mass ilc-trial): learning curves, convergence maps"),
    "envelope": ("afcjax.reports.envelope_report", "the LQ envelope against every controller (comfort vs road holding)"),
    "fronts": ("afcjax.front_study", "every shipped trade-off front (tune sweeps/front_*.yaml) against the envelope"),
    "figures": ("afcjax.figures", "every committed figure drawn again from its committed data (no simulation)"),
}


# Said once, in every command's --help and in the console script's usage.
REFERENCE = ("Files: README.md 'Sweep files' and 'Tuning'; every parameter (unit, default, range, who reads it): "
             "docs/PARAMETERS.md (afcjax sweep --list-params); every result column: docs/METRICS.md.")
EXIT_CODES = ("Exit codes: 0 done, 1 a run failed, 2 bad input or usage, 130 interrupted (finished work kept), "
              "141 the reader of its output closed the pipe (| head).")


def usage() -> str:
    lines = ["usage: afcjax COMMAND [options]   (afcjax COMMAND --help for each; afcjax --version)", "", "commands:"]
    lines += [f"  {name:<8} {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", REFERENCE, EXIT_CODES]
    return "\n".join(lines)


def _version() -> str:
    import afcjax  # its __version__ also covers a source tree that was never installed

    return f"afcjax {afcjax.__version__}"


class Paragraphs(argparse.HelpFormatter):
    """Wraps each blank-line-separated paragraph of a description or epilog on its own (the default
    formatter runs them into one)."""

    def _fill_text(self, text, width, indent):
        return "\n\n".join(super(Paragraphs, self)._fill_text(part, width, indent) for part in text.split("\n\n"))


def summary(doc: str) -> str:
    """A command's description from its module docstring: the first paragraph, without the leading
    "`python -m afcjax.NAME`: " and starting with a capital."""
    first = doc.split("\n\n")[0].strip()
    if first.startswith("`") and ": " in first:  # "`python -m afcjax.X ...` (`afcjax x`): what it does"
        first = first.split(": ", 1)[1]
    return first[:1].upper() + first[1:]


def parser(prog: str, description: str, epilog: str | None = None, quiet: str = "no progress output",
           **kw) -> argparse.ArgumentParser:
    """The parser of one command, with the options every command shares: -V/--version, and -q/--quiet
    or -v/--verbose (-vv); its --help ends with the file reference and the exit codes, each a paragraph."""
    kw.setdefault("formatter_class", Paragraphs)
    ap = argparse.ArgumentParser(prog=prog, description=description,
                                 epilog="\n\n".join(filter(None, (epilog, REFERENCE, EXIT_CODES))), **kw)
    ap.add_argument("-V", "--version", action="version", version=_version())
    loud = ap.add_mutually_exclusive_group()
    loud.add_argument("-q", "--quiet", action="store_true", help=quiet)
    loud.add_argument("-v", "--verbose", action="count", default=0,
                      help="also log each compiled program, each chunk and each file written; -vv adds JAX's "
                           "own log of every compilation")
    return ap


class _AboveTheBar(logging.Handler):
    """Log lines printed above a running progress bar, not through it."""

    def emit(self, record):
        from tqdm import tqdm

        tqdm.write(self.format(record), file=sys.stderr)


LOG = logging.getLogger("afcjax")


def parse(ap: argparse.ArgumentParser, argv=None) -> argparse.Namespace:
    """ap.parse_args(argv), then the log level its -v asks for."""
    args = ap.parse_args(argv)
    if not any(isinstance(h, _AboveTheBar) for h in LOG.handlers):
        handler = _AboveTheBar()
        handler.setFormatter(logging.Formatter("afcjax: %(message)s"))
        LOG.addHandler(handler)
        LOG.propagate = False
    LOG.setLevel(logging.INFO if args.verbose else logging.WARNING)
    import jax

    jax.config.update("jax_log_compiles", args.verbose > 1)  # set every time: one process may parse twice
    return args


def quietly(main, *args) -> int:
    """main(*args)'s exit code; a reader that closes the pipe early (`afcjax figures --list | head`)
    ends the command without a traceback, with the shell's code for SIGPIPE (141). A broken pipe
    anywhere else (a socket, a worker) is raised as any error is."""
    try:
        code = main(*args) or 0
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # Python flushes stdout again at exit
        return 141


def _stdout_closed() -> bool:
    """Has the reader of stdout gone (a pipe's write end polls POLLERR once its reader closes)?"""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poll.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows), or stdout is not a file
        return False


def run(main):
    """`python -m afcjax.NAME`: sys.exit with main()'s code (see quietly)."""
    sys.exit(quietly(main))


def main(argv=None) -> int:
    return quietly(_dispatch, sys.argv[1:] if argv is None else argv)


def _dispatch(argv) -> int:
    if argv and argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    if argv and argv[0] in ("-V", "--version"):
        print(_version())
        return 0
    if not argv:  # a usage error, as argparse treats a missing argument
        print(usage(), file=sys.stderr)
        return 2
    if argv[0] not in COMMANDS:
        print(f"afcjax: unknown command {argv[0]!r}\n\n{usage()}", file=sys.stderr)
        return 2
    import importlib

    mod = importlib.import_module(COMMANDS[argv[0]][0])
    return mod.main(argv[1:]) or 0


if __name__ == "__main__":
    run(main)
