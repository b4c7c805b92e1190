"""How the cases still to run are cut into tasks for the workers: consecutive chunks in plan
order, or longest first in chunks of about the same cost when the study estimates them."""
from __future__ import annotations

from collections.abc import Sequence

#: Cases go to the workers in chunks, about this many chunks per worker (so the work stays
#: balanced) and at most MAX_CHUNK cases each (so a kill loses little): one task per case
#: costs more per case than the cheapest cases themselves (BENCHMARKS.md, "Study engine").
CHUNKS_PER_WORKER = 8


MAX_CHUNK = 32


def chunks(cases: Sequence, workers: int) -> list[list]:
    """``cases`` cut into consecutive chunks for ``workers`` workers."""
    size = max(1, min(MAX_CHUNK, -(-len(cases) // (CHUNKS_PER_WORKER * max(1, workers)))))
    return [list(cases[i:i + size]) for i in range(0, len(cases), size)]


#: With case costs, a chunk holds about 1 / (COST_CHUNKS_PER_WORKER * workers) of the whole
#: work: the long cases go alone, the short ones together (few tasks), the last ones small.
COST_CHUNKS_PER_WORKER = 64


def cost_chunks(items: Sequence, costs: Sequence[float], workers: int) -> list[list]:
    """``items`` longest first (the estimated ``costs``; ties in the given order), cut into
    consecutive chunks of about the same cost and at most :data:`MAX_CHUNK` items: handed
    out in this order, the work ends about together on every worker (longest processing
    time first)."""
    order = sorted(range(len(items)), key=lambda i: -float(costs[i]))
    target = sum(float(c) for c in costs) / (COST_CHUNKS_PER_WORKER * max(1, workers))
    out, chunk, load = [], [], 0.0
    for i in order:
        if chunk and (load + float(costs[i]) > target or len(chunk) >= MAX_CHUNK):
            out.append(chunk)
            chunk, load = [], 0.0
        chunk.append(items[i])
        load += float(costs[i])
    if chunk:
        out.append(chunk)
    return out
