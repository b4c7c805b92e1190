"""Differential evolution (``scipy.optimize.differential_evolution``) for the link lengths,
two of them, both returning the :class:`~solvers.result.DesignResult` of every solver and
both verified on the fine grid against *our* constraints:

* :mod:`solvers.de.constrained`: DE on our problem, the same named constraint groups and
  objectives as the NLP (:func:`solve_de`);
* :mod:`solvers.de.paper`: the paper's own method (section 4, eqs 24-33), as printed and in
  its intended reading (:func:`solve_paper_de`; the paper's tube stage is sized by
  :mod:`solvers.tube_sizing` instead, :mod:`solvers.de.paper` says why).

The equations they evaluate live in :mod:`formulation`: the population kernel in
:mod:`formulation.population`, the paper's printed forms in :mod:`formulation.paper_model`.
"""
from .common import NAN_VIOLATION
from .constrained import DE_GROUPS, RANGE_BAND, DEConstraints, DEObjective, solve_de
from .paper import PAPER_POPULATION, solve_paper_de

__all__ = ["DE_GROUPS", "NAN_VIOLATION", "PAPER_POPULATION", "RANGE_BAND", "DEConstraints", "DEObjective",
           "solve_de", "solve_paper_de"]
