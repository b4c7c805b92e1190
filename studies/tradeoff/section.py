"""``ankle-design reproduce``'s "tradeoff": two fronts, transmission against compactness and
transmission against smoothness, with the configured device (the paper's) placed against
each, a sentence each on what a designer gives up, records under ``data/tradeoff_<B>/``.

Kept small (the main job's time): five points per front with ``--quick``, nine otherwise,
one chain each, run in this process on the 360-angle NLP grid (the smoothness peaks between
coarser grid angles), four starts per anchor."""
from __future__ import annotations

from pathlib import Path

from formulation.problem import OBJECTIVE_UNITS

from . import TradeoffConfig, run_study
from .front import STRAIGHT_BULGE
from .outputs import TABLE_FORMATS, plot_front, summarise, table_caption, table_columns, table_rows

FRONTS = (("transmission", "compact"), ("transmission", "smoothness"))
#: what the objectives are, in the section's words
WORDS = {"transmission": "the worst transmission-angle deviation", "compact": "the total link length",
         "smoothness": "the peak ankle acceleration per unit crank speed squared",
         "speed": "the peak ankle velocity per unit crank speed", "torque": "the peak input torque",
         "paper": "the paper's objective"}


def section_config(rconfig, objectives) -> TradeoffConfig:
    """The front's study at the reproduce settings (fewer points with --quick)."""
    return TradeoffConfig(objectives=tuple(objectives), points=5 if rconfig.quick else 9, grid_points=360,
                          transmission_min_deg=rconfig.transmission_min_deg,
                          transmission_max_deg=rconfig.transmission_max_deg, starts=4, chains=1,
                          reference_mm=tuple(rconfig.design.lengths.as_mm()), design=rconfig.design, jobs=1)


def _v(value: float, name: str) -> str:
    return f"{value:.4g} {OBJECTIVE_UNITS[name]}"


def trade_sentence(summary: dict) -> str:
    """What a designer gives up along the front, from its two ends."""
    a, b = summary["objectives"]
    front = summary["front"]
    if len(front) < 2:
        return f"One design is best in both {a} and {b} here: there is nothing to trade."
    best_b, best_a = front[0]["objectives"], front[-1]["objectives"]
    gain, cost = best_b[a] - best_a[a], best_a[b] - best_b[b]
    shape = ("nearly straight, so each step costs about the same" if summary["knee_bulge"] < STRAIGHT_BULGE
             else f"bent, with its knee {100 * summary['knee_bulge']:.0f} % of the span below the straight line")
    return (f"{a.capitalize()} against {b}: going from the best {b} ({_v(best_b[b], b)}, {a} {_v(best_b[a], a)}) "
            f"to the best {a} ({_v(best_a[a], a)}) lowers {WORDS[a]} by {_v(gain, a)} "
            f"({100 * gain / best_b[a]:.1f} %) and costs {_v(cost, b)} ({100 * cost / best_b[b]:.1f} %) of "
            f"{WORDS[b]}: on average {gain / cost:.3g} {OBJECTIVE_UNITS[a]} of {a} per {OBJECTIVE_UNITS[b]} of {b}; "
            f"the front is {shape}.")


def placement_sentence(summary: dict) -> str:
    """How far from the front the reference device is, and in which direction."""
    a, b = summary["objectives"]
    ref = summary["reference"]
    if ref is None:
        return ""
    o = ref["objectives"]
    text = f"The paper's device ({a} {_v(o[a], a)}, {b} {_v(o[b], b)})"
    if not ref["feasible"]:
        text += f" is off the constraints ({ref['worst_group']} by {ref['max_violation']:.2g} in its normalised units)"
    parts = []
    if ref["gap_a"] is not None:
        parts.append(f"at its own {b} the front reaches {a} {_v(ref['front_a_at_its_b'], a)}, "
                     f"{_v(ref['gap_a'], a)} {'better' if ref['gap_a'] > 0 else 'worse'}")
    if ref["gap_b"] is not None:
        parts.append(f"at its own {a} the front needs {_v(abs(ref['gap_b']), b)} "
                     f"{'less' if ref['gap_b'] > 0 else 'more'} {b}")
    if parts:
        text += ("; " if not ref["feasible"] else ": ") + "; ".join(parts)
    return text + "."


def reproduce_section(ctx) -> None:
    """Both fronts: tables/tradeoff_<B>.tex, figures/tradeoff_<B>, the sentences, the records."""
    headline = {}
    for objectives in FRONTS:
        config = section_config(ctx.config, objectives)
        b = objectives[1]
        data_dir = Path(ctx.out_dir) / "data" / f"tradeoff_{b}"
        data_dir.mkdir(parents=True, exist_ok=True)
        summary = summarise(run_study(config, data_dir), config)
        ctx.paragraph(trade_sentence(summary) + " " + placement_sentence(summary))
        ctx.table(f"tradeoff_{b}", table_rows(summary), table_columns(summary), table_caption(summary, config),
                  TABLE_FORMATS)
        ctx.figure(f"tradeoff_{b}", f"Pareto front of {objectives[0]} against {b}: verified points (line), the knee "
                   "(star) and the paper's device (diamond) with its distance to the front at its own value of "
                   "each objective (dotted).",
                   lambda stem, s=summary: plot_front(s, stem, ctx.dpi), width=0.7)
        headline[b] = {"points": len(summary["front"]), "failed": len(summary["failed"]),
                       "ends": [p["objectives"] for p in summary["front"][::max(1, len(summary["front"]) - 1)]],
                       "knee": summary["knee"],
                       "reference_gap_a": (summary["reference"] or {}).get("gap_a"),
                       "reference_gap_b": (summary["reference"] or {}).get("gap_b")}
    ctx.summary.update(headline)


def compiled_structures(rconfig) -> list:
    """The NLP structures this section solves, (problem, multi-setting): each front's anchors
    (either objective alone) and its chains (the first under a limit on the second; the
    limit's value is a parameter, not structure), whose pieces ``ankle-design reproduce``
    starts compiling at its start."""
    out = []
    for objectives in FRONTS:
        config = section_config(rconfig, objectives)
        out += [(config.problem(o), False) for o in objectives]
        out.append((config.problem(objectives[0], limit_value=0.0), False))
    return out
