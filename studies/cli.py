"""The `ankle-design` command line: one table of subcommands, each a module with
``add_arguments(parser)``, ``prepare(args)`` (every check of the input, and the output
directory; raises ValueError for bad input) and ``execute(args, prepared) -> exit code``, or
a module whose ``COMMAND`` (:class:`studies.command.Command`) is generated from its study's
config. A study of another package (or a single file on the path) adds its command through
the entry-point group ``ankle_design.studies`` (``name = module:COMMAND``, found with
importlib.metadata); a built-in name wins over one of theirs.

Exit codes: 0 done, 1 the study ran but reports a failure (e.g. an optimizer that did not
converge), or its stdout's reader went away (``| head``: quietly, the written files complete),
2 bad input (a one-line message on stderr, no traceback).

Every input is checked before any work starts (studies.validate, the dataclasses' own
validation). An unexpected exception inside a study never reaches the user as a traceback:
the studies with records keep a failed case's or section's traceback in its record
(``compare``: ``records/<case>.json``, ``reproduce``: ``records/<section>.json``), and
anything that escapes a study is caught here, its traceback written to a file in the
system's temporary directory (not the working directory: a crash should not litter it),
and reported in one line on stderr naming the exception and that file, exit code 1.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import os
import sys
import tempfile
import traceback


SUBCOMMANDS = {
    "analyze": ("studies.analyze", "evaluate one design over the crank cycle"),
    "optimize": ("studies.optimize", "find an optimal design with IPOPT or differential evolution"),
    "reproduce": ("studies.paper.cli", "recompute the paper's results and write tables, figures and a report"),
    "compare": ("studies.compare.cli", "IPOPT against differential evolution over K seeds: records, CSV, LaTeX table, figures"),
    "robustness": ("studies.robustness.cli", "how reliably each solver reaches a verified optimum from K starts, per "
                   "problem variant; locally or on a Dask cluster"),
    "tolerance": ("studies.tolerance.cli", "sensitivities, tolerance budget, tolerance Monte Carlo and the as-built "
                  "lengths of the prototype's 84 deg"),
    "classical": ("studies.classical.cli", "the classical crank-rocker problem: the least worst transmission-angle "
                  "deviation over rocker swings x time ratios, both families of slow stroke, as a table and a chart"),
    "patients": ("studies.patients", "patient-size what-if: a device checked for a patient (torque, stress, range "
                 "of motion), the device a patient needs, cohorts, percentile patients and a population sweep"),
    "build": ("studies.build.cli", "from a design to parts: link drawings (DXF, PDF), a bill of materials and, with "
              "the cad extra, a 3D assembly with a clearance check over the crank cycle"),
    "tradeoff": ("studies.tradeoff.cli", "the Pareto front of two objectives by the epsilon-constraint method, every "
                 "point verified, with the knee and the paper's device placed against it"),
    "accommodation": ("studies.accommodation.cli", "who in a population (NHANES, ankle norms) a device fits, and the K "
                      "crank settings that fit the most people"),
    "serve": ("ankle_design.web.command", "the patient check and cohort upload as a local web app and JSON API "
              "(loopback by default; beyond it only with an access token)"),
}


#: the entry-point group through which another package adds a study's command
ENTRY_POINT_GROUP = "ankle_design.studies"


def plugin_commands() -> dict:
    """{name: its entry point} of the commands other packages add (not the built-in names)."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
            if ep.name not in SUBCOMMANDS}


def _target(module):
    """What runs a subcommand: the module's generated ``COMMAND``, or the module itself."""
    return getattr(module, "COMMAND", module)


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit code 2), no usage block."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(str(message).split())}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or, with ``command`` (a name in SUBCOMMANDS), one in
    which only that subcommand has its options: the other subcommands' modules are then not
    imported, so `ankle-design optimize` does not pay for the imports of reproduce's
    figures or compare's tables (start-up time; tests/project/test_startup.py)."""
    parser = OneLineParser(
        prog="ankle-design",
        description="Optimal design of the crank-rocker ankle-rehabilitation device.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in SUBCOMMANDS.items():
        # no abbreviations: a --config file defers to the options given, which must be
        # recognisable by their full names
        p = sub.add_parser(name, help=help_text, description=help_text, allow_abbrev=False)
        if command is None or name == command:
            _target(importlib.import_module(module)).add_arguments(p)
        p.set_defaults(_module=module)
    if command is None or command not in SUBCOMMANDS:
        for name, ep in plugin_commands().items():
            target = ep.load()
            p = sub.add_parser(name, help=target.help, description=target.help, allow_abbrev=False)
            target.add_arguments(p)
            p.set_defaults(_module=ep.module, _entry_point=ep)
    return parser


def _command(argv) -> str | None:
    """The subcommand named by ``argv``, or None (no arguments, --help, a misspelt
    command: then the whole parser reports it). The top-level parser has no option but
    --help, so a subcommand is always the first argument."""
    return argv[0] if argv and not argv[0].startswith("-") else None


def _parse(parser: argparse.ArgumentParser, argv):
    """parse_args, but a value left over is reported by the subcommand's parser, so the
    line names the command (``ankle-design analyze: error: unrecognized arguments: 72``)."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command(argv))
    args = _parse(parser, argv)
    args._argv = argv  # which options were given
    from .command import Command

    module = (args._entry_point.load() if hasattr(args, "_entry_point")
              else _target(importlib.import_module(args._module)))
    execute = module.run if isinstance(module, Command) else module.execute
    try:
        prepared = module.prepare(args)
    except ValueError as exc:  # DesignError, ConfigError, UsageError, a config's own check
        print(f"ankle-design {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ankle-design {args.command}: interrupted", file=sys.stderr)
        return 130
    try:
        # past prepare() the input is valid: whatever raises now is a failure (exit 1),
        # even a ValueError from deep inside, never "bad input"
        return execute(args, prepared)
    except KeyboardInterrupt:
        print(f"ankle-design {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): not a bug; the files the study wrote
        # are complete. Point stdout at devnull so the interpreter's last flush cannot fail.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # a bug, not bad input: one line, the traceback in a file
        where = _write_traceback(args.command)
        print(f"ankle-design {args.command}: internal error: {_one_line(exc)}"
              + (f" (traceback in {where})" if where else ""), file=sys.stderr)
        return 1


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _write_traceback(command: str) -> str | None:
    """The current exception's traceback in a new file in the temporary directory; its
    path, or None when even that cannot be written."""
    try:
        with tempfile.NamedTemporaryFile("w", prefix=f"ankle-design-{command}-", suffix=".traceback.txt",
                                         delete=False, encoding="utf-8") as fh:
            fh.write(traceback.format_exc())
            return fh.name
    except OSError:
        return None


if __name__ == "__main__":
    sys.exit(main())
