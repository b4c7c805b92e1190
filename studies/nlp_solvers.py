"""The NLP solvers one process builds, once per problem structure, for every study that
solves the NLP there (compare and robustness: `ankle-design reproduce` runs both on one pool,
and a worker builds each NLP once for both)."""
from __future__ import annotations

from formulation.problem import ProblemConfig

from . import engine


class ProcessSolvers:
    """NLP solvers (solvers.registry's names) built once per problem structure, within one
    process."""

    def __init__(self):
        self._built, self.build_time_s = {}, {}

    def get(self, problem: ProblemConfig, name: str):
        """The solver ``name`` (:data:`solvers.registry.NLP_SOLVERS`) of ``problem``'s structure,
        built on first use; the full-grid IPOPT's build time is kept per structure."""
        from solvers.registry import build_solver

        key = problem.structure_key()
        slot = (key, name)
        if slot not in self._built:
            solver = build_solver(name, problem)
            self._built[slot] = solver
            if name == "ipopt":
                self.build_time_s[key] = solver.build_time_s
        return self._built[slot]


def process_solvers() -> ProcessSolvers:
    """The IPOPT solvers of this process, built once per structure for every study that
    solves the NLP here (compare and robustness: ``ankle-design reproduce`` runs both on
    one pool, and a worker builds each NLP once for both)."""
    return engine.process_cache("studies.nlp-solvers").setdefault("solvers", ProcessSolvers())
