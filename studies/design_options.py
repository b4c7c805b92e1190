"""The design options every single-design command takes (``analyze``, ``tolerance``): the
four link lengths and the external load, and the checked :class:`Design` they make."""
from __future__ import annotations

import argparse

from formulation.design import MAX_LOAD_ARM_M, MAX_LOAD_FORCE_N, Design, ExternalLoad, LinkLengths
from formulation.grashof import require_crank_rocker
from formulation.paper_values import PAPER_LENGTHS_MM

from .validate import check_load, finite_float, naming


def add_lengths_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--lengths", nargs="+", type=finite_float, default=list(PAPER_LENGTHS_MM),
                        metavar="MM", help="r1 r2 r3 r4: ground, crank, coupler, rocker, mm, each in "
                        "(0, 2000], a crank-rocker (default: the paper's %(default)s)")


#: the help of --load, --load-arm and --load-direction, ``{default}`` their default (the
#: options of build's config, studies/build/__init__.py, say the same)
LOAD_HELP = (f"external load F_E on the rocker, N, in (0, {MAX_LOAD_FORCE_N:g}] (default: {{default:.2f}}, the "
             "foot + shank weight of the 150 kg subject)",
             f"arm r_E of F_E from the rocker pivot O4 along the rocker, mm, in (0, {1000 * MAX_LOAD_ARM_M:g}] "
             "(default: {default})",
             "direction of F_E from +X2, degrees, in [-360, 360] (default: {default}, down)")


def add_load_arguments(parser: argparse.ArgumentParser) -> None:
    d = ExternalLoad()
    for flag, metavar, default, text in zip(("--load", "--load-arm", "--load-direction"), ("N", "MM", "DEG"),
                                            (d.force_n, 1000 * d.arm_m, d.direction_deg), LOAD_HELP):
        parser.add_argument(flag, type=finite_float, default=default, metavar=metavar,
                            help=text.format(default=default))


def design_from_args(args) -> Design:
    """The design of ``--lengths`` and the load options, each checked and named on error."""
    if len(args.lengths) != 4:
        raise ValueError(f"--lengths = {args.lengths}: expected 4 lengths r1 r2 r3 r4 in mm, "
                         f"got {len(args.lengths)}")
    with naming("--lengths"):
        lengths = require_crank_rocker(LinkLengths.from_mm(*args.lengths))
    check_load(args.load, args.load_arm)
    with naming("--load-direction"):
        load = ExternalLoad(force_n=args.load, direction_deg=args.load_direction,
                            arm_m=args.load_arm / 1000.0)
    return Design(lengths=lengths, load=load)
