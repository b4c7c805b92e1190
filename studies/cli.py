"""The `ankle-design` command line: one table of subcommands, each a module with
``add_arguments(parser)`` and ``run(args) -> exit code``.

Exit codes: 0 done, 1 the study ran but reports a failure (e.g. an optimizer that did not
converge), 2 bad input (a one-line message on stderr, no traceback).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from formulation.design import DesignError

SUBCOMMANDS = {
    "analyze": ("studies.analyze", "evaluate one design over the crank cycle"),
    "optimize": ("studies.optimize", "find an optimal design with IPOPT or differential evolution"),
    "reproduce": ("studies.reproduce", "recompute the paper's results and write tables, figures and a report"),
    "compare": ("studies.compare", "IPOPT against differential evolution over K seeds: records, CSV, LaTeX table, figures"),
    "robustness": ("studies.robustness", "how reliably each solver reaches a verified optimum from K starts, per "
                   "problem variant; locally or on a Dask cluster"),
}


class UsageError(ValueError):
    """Bad command-line input: exit code 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit code 2), no usage block."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="ankle-design",
        description="Optimal design of the crank-rocker ankle-rehabilitation device.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return importlib.import_module(args._module).run(args)
    except (DesignError, UsageError, ValueError) as exc:
        print(f"ankle-design {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ankle-design {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
