"""The `afcjax` console script: afcjax sweep FILE | paper | tune FILE | ride | compare | linear | ilc FILE | envelope | fronts | figures."""
from __future__ import annotations

import sys

COMMANDS = {
    "sweep": ("afcjax.sweep", "run a sweep file: robustness maps over scenarios x controllers"),
    "paper": ("afcjax.paper", "reproduce the paper's figures 10-14 (PD vs AFC)"),
    "tune": ("afcjax.tune", "tune gains by gradient descent over a scenario batch"),
    "ride": ("afcjax.ride_report", "ride figures: road PSD, comfort vs road holding, trace, response PSDs"),
    "compare": ("afcjax.compare", "tuned against tuned: each tune file's gains on the shared batch"),
    "linear": ("afcjax.linear_report", "linear analysis: modes, frequency responses, Bode and pole figures, band"),
    "ilc": ("afcjax.ilc", "learning over trials (mass ilc-trial): learning curves, convergence maps"),
    "envelope": ("afcjax.envelope_report", "the LQ envelope against every controller (comfort vs road holding)"),
    "fronts": ("afcjax.front_study", "every shipped trade-off front (tune sweeps/front_*.yaml) against the envelope"),
    "figures": ("afcjax.figures", "every committed figure drawn again from its committed data (no simulation)"),
}


def usage() -> str:
    lines = ["usage: afcjax COMMAND [options]   (afcjax COMMAND --help for each; afcjax --version)", "", "commands:"]
    lines += [f"  {name:<8} {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "Files: README.md 'Sweep files' and 'Tuning'; every parameter: docs/PARAMETERS.md "
              "(afcjax sweep --list-params).", "Exit codes: 0 done, 1 a run failed, 2 bad input or usage, 130 interrupted."]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    if argv and argv[0] in ("-V", "--version"):
        from importlib.metadata import version

        print(f"afcjax {version('afcjax')}")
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
    sys.exit(main())
