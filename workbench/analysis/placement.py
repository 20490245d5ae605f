r"""How many actuators, and where: scores of actuator sets and the search.

The paper ends Sec. V on an open question: a single actuator can control
the whole spacecraft, "but the question remains as to how good a job it
can do". Here a set S of k candidate actuators (columns of ``B_q``, from
panel points and platform torques by Eqs. 50, or given as data) is scored
on the designed modes D (the lowest r) of the plant's modal basis, with
``B_w = P^T [B_q; 0]`` (2n x c for c candidates), ``B_D`` its rows of the
designed modes and ``B_U`` the others:

``realization`` (minimize)
    The realization residual of the design's modal damping law (Eq. 16),
    realized by least squares through S (laws/realization.py):
    ``|K - Pi_S K|_F / |K|_F`` with ``Pi_S = B_w,S B_D,S^+`` and ``K`` the
    law's modal gain on D. 0: the actuators give the ideal modal forces.
``reach`` (maximize)
    The weakest designed mode's reach: ``min_{r in D} |B_w,r,S|_F``, the
    norm of the pair of rows ``(xi_r, eta_r)`` of ``B_w`` over S, the modal
    force a unit force of every actuator puts on mode r.
``gramian`` (maximize)
    The smallest eigenvalue of the controllability gramian of the designed
    modes damped by the law, ``A_D W + W A_D^T + B_D,S B_D,S^T = 0`` with
    ``A_D = (A + K)_D``: the energy needed to reach the hardest direction
    is its inverse.
``max_real_part`` (minimize)
    The largest real part of the poles of ``A + Pi_S K``, the modal plant
    closed by the law realized through S (stability, spillover included).

Every score reuses what does not depend on S, computed once per design
(`PlacementProblem`): the modal basis, ``B_w`` of every candidate, the Gram
matrices ``B_D^T B_D``, ``B_U^T B_U``, the products ``B_D^T K``, each
candidate's gramian ``W_j`` (the gramian is linear in ``B B^T``, so
``W_S = sum_{j in S} W_j``). With ``G = B_D,S^T B_D,S`` and
``H = B_D,S^T K_D``,

.. math:: |K - \Pi_S K|_F^2 = |K_D|_F^2 - \mathrm{tr}(H^T G^+ H)
          + \mathrm{tr}(X^T B_U,S^T B_U,S X), \qquad X = G^+ H,

which costs ``O(k^3 + k^2 r)`` per set instead of a least-squares solve with
2n rows. ``G^+`` drops eigenvalues of G below `RANK_RTOL` times its largest
(singular values of ``B_D,S`` below 1e-6 of the largest): a set with an
actuator dependent on the others scores as the set without it.

The search (`search_placement`) is exhaustive while the number of
combinations is at most ``exhaustive_limit``, and otherwise greedy (add the
best candidate k times) followed by swap refinement (replace a member by a
non-member while that improves the score, best swap first), repeated from
`RESTARTS` seeded random sets (a swap search can stop at a local optimum).
"""

import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from ..checks import check_flag, check_names, integers_in_range, optional_instance_of, read_only
from ..designs import Design
from ..display import fmt, html_table, one_line, short_names
from ..errors import (
    ArgumentError,
    ArgumentTypeError,
    DesignFileError,
    ResourceLimitError,
    UncontrollableError,
    WorkbenchError,
)
from ..laws import ModalDamping, design_lqr, realize
from ..limits import MAX_MEMORY, format_bytes
from ..plant import Actuators, ModalBasis
from ..progress import QUIET, ProgressLike, check_progress
from ..schema import PlacementSpec
from ..types import ArrayLike, BoolArray, FloatArray, IntArray
from .comparison import first_law, metrics_row, settings

__all__ = [
    "CRITERIA",
    "Placement",
    "PlacementProblem",
    "evaluate_placement",
    "place_actuators",
    "placement_curve",
    "placement_problem",
    "search_placement",
]

#: Criterion name to (goal, description).
CRITERIA = {
    "realization": ("min", "realization residual of the modal law"),
    "reach": ("max", "weakest designed mode's reach |B_w,r|"),
    "gramian": ("max", "smallest eigenvalue of the damped gramian"),
    "max_real_part": ("min", "largest real part of the realized loop's poles"),
}

#: Eigenvalues of ``B^T B`` below this share of the largest are dropped.
RANK_RTOL = 1e-12

#: A designed mode whose modal force from a set is below this share of the
#: largest candidate's is not reached by the set.
REACH_RTOL = 1e-9

#: Damping ratio of the law used when the design has no modal damping law.
DEFAULT_DAMPING_RATIO = 0.05

#: Swap refinements from seeded random sets after the greedy start's.
RESTARTS = 32

#: Elements of the stacked per-set arrays scored at once.
_BATCH_ELEMENTS = 4_000_000

#: A set of candidates (their indices) and its loss (`_Best`).
_Ranked = tuple[tuple[int, ...], float]


class _Parts(TypedDict):
    """What `PlacementProblem._parts` holds."""

    gram_designed: FloatArray
    gram_rest: FloatArray
    cross: FloatArray
    gain_norm2: float
    pairs: FloatArray
    reach_floor: float


def _check_design(design: object) -> None:
    if not isinstance(design, Design):
        raise ArgumentTypeError(
            f"design must be a Design (load_design); got {type(design).__name__}"
        )


def _check_criterion(criterion: str) -> str:
    if criterion not in CRITERIA:
        raise ArgumentError(f"criterion must be one of {', '.join(CRITERIA)}; got {criterion!r}")
    return criterion


@dataclass(frozen=True, eq=False)
class PlacementProblem:
    """The quantities every set's score reuses (built by `placement_problem`).

    Attributes
    ----------
    modes : ModalBasis
    candidates : Actuators
        Every candidate actuator.
    law : ModalDamping
        The modal damping law on the designed modes (zero on the others).
    designed_modes : int
        r: the criteria look at the lowest r modes.
    influence : ndarray, shape (2n, c)
        ``B_w`` of every candidate.
    """

    modes: ModalBasis = field(repr=False)
    candidates: Actuators = field(repr=False)
    law: ModalDamping = field(repr=False)
    designed_modes: int
    influence: FloatArray = field(repr=False)

    def __repr__(self) -> str:
        return one_line(
            "PlacementProblem",
            [
                f"{self.candidates.p} candidates ({short_names(self.names)})",
                f"n={self.modes.n}",
                f"{self.designed_modes} designed modes",
            ],
        )

    @property
    def names(self) -> tuple[str, ...]:
        """The candidates' names, in order."""
        return self.candidates.names

    @cached_property
    def gain(self) -> FloatArray:
        """``K_D``: the law's modal gain on the designed coordinates (2r x 2r)."""
        rows = 2 * self.designed_modes
        return self.law.gain(self.modes.n)[:rows, :rows]

    @cached_property
    def _parts(self) -> _Parts:
        rows = 2 * self.designed_modes
        designed, rest = self.influence[:rows], self.influence[rows:]
        pairs = (designed**2).reshape(self.designed_modes, 2, -1).sum(axis=1)  # r x c
        return {
            "gram_designed": designed.T @ designed,
            "gram_rest": rest.T @ rest,
            "cross": designed.T @ self.gain,  # c x 2r
            "gain_norm2": float(np.sum(self.gain**2)),
            "pairs": pairs,
            "reach_floor": REACH_RTOL**2 * max(float(pairs.max()), 1e-300),
        }

    @cached_property
    def gramians(self) -> FloatArray:
        """``W_j`` (c, 2r, 2r): each candidate's gramian on the damped designed modes.

        The damped modal plant ``A_D = (A + K)_D`` is block diagonal (one
        2 x 2 block per mode), so block (r, s) of every ``W_j`` solves the 2 x 2
        Sylvester equation ``A_r X + X A_s^T = -b_r b_s^T``: one 4 x 4 inverse
        per pair of modes, for all candidates at once.
        """
        rows, modes = 2 * self.designed_modes, self.designed_modes
        rates = self.law.rates_for(self.modes.n)[:modes]
        if (rates <= 0).any():
            undamped = int(np.flatnonzero(rates <= 0)[0]) + 1
            raise ArgumentError(
                f"the gramian criterion needs every designed mode damped by the modal law: "
                f"mode {undamped} has rate 2 zeta w = 0, so its gramian is unbounded (give it a "
                "positive rate, or design on fewer modes: designed_modes)"
            )
        closed = (self.modes.A + self.law.gain(self.modes.n))[:rows, :rows]
        need = 8.0 * 1.5 * self.candidates.p * rows * rows  # the gramians, a chunk's temporaries
        if need > MAX_MEMORY:
            raise ResourceLimitError(
                f"the gramian criterion on {modes} designed modes with {self.candidates.p} "
                f"candidates would need {format_bytes(need)}; the limit is "
                f"{format_bytes(MAX_MEMORY)} (design on fewer modes: designed_modes)"
            )
        blocks = np.stack([closed[2 * r : 2 * r + 2, 2 * r : 2 * r + 2] for r in range(modes)])
        eye = np.eye(2)
        # vec(A_r X + X A_s^T) = (I (x) A_r + A_s (x) I) vec X, column-major vec
        sylvester = np.einsum("ab,rcd->racbd", eye, blocks).reshape(modes, 1, 4, 4) + np.einsum(
            "sab,cd->sacbd", blocks, eye
        ).reshape(1, modes, 4, 4)
        inverse = np.linalg.inv(sylvester)  # (r, s, 4, 4)
        columns = self.influence[:rows].reshape(modes, 2, -1)  # b[r, :, j]
        gramians = np.empty((self.candidates.p, rows, rows))
        chunk = max(1, self.candidates.p // 8)
        for start in range(0, self.candidates.p, chunk):
            part = columns[:, :, start : start + chunk]
            # vec(b_r b_s^T)[2 p + q] = b_s[p] b_r[q]
            right = np.einsum("spj,rqj->rspqj", part, part).reshape(modes, modes, 4, -1)
            solution = -np.einsum("rsab,rsbj->rsaj", inverse, right)  # vec X_rs per candidate
            # X_rs[q, p] = vec[2 p + q]: W_j[2 r + q, 2 s + p]
            blocks_of = solution.reshape(modes, modes, 2, 2, -1)  # (r, s, p, q, j)
            gramians[start : start + chunk] = np.einsum("rspqj->jrqsp", blocks_of).reshape(
                -1, rows, rows
            )
        return read_only(0.5 * (gramians + np.swapaxes(gramians, 1, 2)))

    def indices(self, names: Sequence[str]) -> IntArray:
        """Candidate positions of `names` (a set of candidate names).

        Parameters
        ----------
        names : sequence of str
            Distinct candidate names.

        Returns
        -------
        ndarray of int
            Their positions among the candidates, in the order of `names`.
        """
        if isinstance(names, str):
            raise ArgumentTypeError(f"names must be a sequence of candidate names; got {names!r}")
        unknown = [name for name in names if name not in self.names]
        if unknown:
            raise ArgumentError(
                f"unknown candidate(s) {', '.join(map(str, unknown))} "
                f"(candidates: {short_names(self.names)})"
            )
        if len(set(names)) != len(names):
            raise ArgumentError(f"names must be distinct; got {list(names)}")
        return np.array([self.names.index(name) for name in names])

    def score(self, names: Sequence[str], criterion: str = "realization") -> float:
        """The score of one set of candidates, by name.

        Parameters
        ----------
        names : sequence of str
            The set's candidates.
        criterion : str
            One of `CRITERIA`.

        Returns
        -------
        float
        """
        return float(self.scores(self.indices(names)[None, :], criterion)[0])

    def scores(self, sets: ArrayLike, criterion: str = "realization") -> FloatArray:
        """Scores of many sets of the same size: `sets` (N, k) of candidate indices.

        Parameters
        ----------
        sets : array_like of int, shape (N, k)
            Each row a set of distinct candidate indices.
        criterion : str
            One of `CRITERIA`.

        Returns
        -------
        ndarray, shape (N,)
        """
        _check_criterion(criterion)
        sets = np.asarray(sets)
        if sets.ndim != 2 or sets.shape[1] < 1 or sets.dtype.kind not in "iu":
            raise ArgumentError(
                f"sets must be an integer array of shape (N, k), k >= 1; got {sets.dtype} "
                f"of shape {sets.shape}"
            )
        c = self.candidates.p
        if sets.size and (sets.min() < 0 or sets.max() >= c):
            raise ArgumentError(f"sets must hold candidate indices in 0..{c - 1}")
        ordered = np.sort(sets, axis=1)
        if (ordered[:, 1:] == ordered[:, :-1]).any():
            raise ArgumentError("sets must not repeat a candidate within a set")
        k, rows = sets.shape[1], 2 * self.designed_modes
        per_set = {
            "realization": k * k + k * rows,
            "reach": k * self.designed_modes,
            "gramian": rows * rows,
            "max_real_part": 4 * self.modes.n**2,
        }[criterion]
        batch = max(1, _BATCH_ELEMENTS // max(per_set, 1))
        scorer = getattr(self, f"_{criterion}")
        return np.concatenate(
            [scorer(sets[start : start + batch]) for start in range(0, len(sets), batch)]
        )

    def _eigen(self, sets: IntArray) -> tuple[FloatArray, FloatArray]:
        """Eigen-decomposition of each set's ``G = B_D,S^T B_D,S`` and the
        inverse of its kept eigenvalues (0 for the dropped ones)."""
        gram = self._parts["gram_designed"][sets[:, :, None], sets[:, None, :]]
        values, vectors = np.linalg.eigh(gram)
        cutoff = RANK_RTOL * np.maximum(values[:, -1:], 1e-300)
        kept = values > cutoff
        inverse = np.where(kept, 1.0 / np.where(kept, values, 1.0), 0.0)
        return vectors, inverse

    def _rotated(self, sets: IntArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``V``, the inverse kept eigenvalues of G, and ``V^T H`` (N, k, 2r)."""
        vectors, inverse = self._eigen(sets)
        return vectors, inverse, np.einsum("nlk,nlr->nkr", vectors, self._parts["cross"][sets])

    @staticmethod
    def _solve(vectors: FloatArray, inverse: FloatArray, rotated: FloatArray) -> FloatArray:
        """``X = G^+ H = V L^+ V^T H`` (N, k, 2r)."""
        return np.einsum("nkl,nl,nlr->nkr", vectors, inverse, rotated)

    def _realization(self, sets: IntArray) -> FloatArray:
        parts = self._parts
        vectors, inverse, rotated = self._rotated(sets)
        kept = np.einsum("nkr,nk->n", rotated**2, inverse)  # tr(H^T G^+ H)
        lost = np.maximum(parts["gain_norm2"] - kept, 0.0)
        if self.designed_modes < self.modes.n:  # what lands on the other modes
            solved = self._solve(vectors, inverse, rotated)
            rest = parts["gram_rest"][sets[:, :, None], sets[:, None, :]]
            lost = lost + np.einsum("nkr,nkl,nlr->n", solved, rest, solved)
        return np.sqrt(lost / parts["gain_norm2"])

    def _reach(self, sets: IntArray) -> FloatArray:
        pairs = self._parts["pairs"]  # r x c
        return np.sqrt(pairs[:, sets].sum(axis=2).min(axis=0))

    def _gramian(self, sets: IntArray) -> FloatArray:
        gramians = self.gramians
        total = gramians[sets[:, 0]]
        for column in range(1, sets.shape[1]):
            total += gramians[sets[:, column]]
        smallest = np.linalg.eigvalsh(0.5 * (total + np.swapaxes(total, 1, 2)))[:, 0]
        return np.maximum(smallest, 0.0)  # a gramian is positive semidefinite: no rounding below 0

    def _max_real_part(self, sets: IntArray) -> FloatArray:
        solved = self._solve(*self._rotated(sets))
        rows = 2 * self.designed_modes
        realized = self.influence[:, sets].transpose(1, 0, 2) @ solved  # N x 2n x 2r
        closed = np.broadcast_to(self.modes.A, (len(sets), *self.modes.A.shape)).copy()
        closed[:, :, :rows] += realized
        return np.linalg.eigvals(closed).real.max(axis=1)

    def reaches_all(self, sets: ArrayLike) -> BoolArray:
        """Whether each set moves every designed mode (N,): some actuator has a
        nonzero modal force on it (for distinct frequencies, PBH controllability
        of the designed modes).

        Parameters
        ----------
        sets : array_like of int, shape (N, k)
            Each row a set of candidate indices.

        Returns
        -------
        ndarray of bool, shape (N,)
        """
        parts = self._parts
        reach = parts["pairs"][:, np.asarray(sets, dtype=int)].sum(axis=2).min(axis=0)
        return reach > parts["reach_floor"]

    def modes_reached(self) -> IntArray:
        """How many designed modes each candidate alone reaches (c,)."""
        return (self._parts["pairs"] > self._parts["reach_floor"]).sum(axis=0)

    def single_scores(self, criterion: str = "realization") -> pd.Series:
        """Each candidate's score alone, as a `pandas.Series` by name.

        Parameters
        ----------
        criterion : str
            One of `CRITERIA`.

        Returns
        -------
        pandas.Series
            Indexed by candidate name.
        """
        values = self.scores(np.arange(self.candidates.p)[:, None], criterion)
        return pd.Series(values, index=pd.Index(self.names, name="candidate"), name=criterion)


def _design_law(design: Design, modes: ModalBasis, designed: int) -> ModalDamping:
    """The design's first modal damping law on the designed modes (or zeta = 0.05)."""
    law, _ = first_law(design, ModalDamping.kind, modes) if design.laws else (None, None)
    rates = (
        2.0 * DEFAULT_DAMPING_RATIO * modes.frequencies
        if law is None
        else law.parameters(modes.n)[ModalDamping.control_parameter]
    )
    return ModalDamping(np.where(np.arange(modes.n) < designed, rates, 0.0))


def placement_problem(
    design: Design,
    candidates: Actuators | None = None,
    designed_modes: int | None = None,
    modes: ModalBasis | None = None,
) -> PlacementProblem:
    """The `PlacementProblem` of a design (its `[placement]` candidates by default).

    Parameters
    ----------
    design : Design
    candidates : Actuators, optional
        Default: ``design.placement.candidates``.
    designed_modes : int, optional
        Default: ``[placement] designed_modes``, else every mode.
    modes : ModalBasis, optional
        The design's modal analysis, if already computed.

    Returns
    -------
    PlacementProblem
    """
    _check_design(design)
    optional_instance_of(modes, "modes", ModalBasis, "a ModalBasis (design.modes()) or None")
    spec = design.placement
    if candidates is None:
        if spec is None:
            raise DesignFileError(
                f"{design.path}: the placement needs candidates: give a [placement] table "
                "(docs/placement.md) or candidates="
            )
        candidates = spec.candidates
    if not isinstance(candidates, Actuators):
        raise ArgumentTypeError(f"candidates must be an Actuators; got {type(candidates).__name__}")
    modes = design.modes() if modes is None else modes
    if candidates.n != modes.n:
        raise ArgumentError(
            f"candidates act on {candidates.n} coordinates; the plant has {modes.n}"
        )
    if designed_modes is None:
        designed_modes = spec.designed_modes if spec is not None else None
    designed = modes.n if designed_modes is None else designed_modes
    if isinstance(designed, bool) or not isinstance(designed, (int, np.integer)):
        raise ArgumentTypeError(f"designed_modes must be an integer; got {designed_modes!r}")
    if not 1 <= designed <= modes.n:
        raise ArgumentError(f"designed_modes must be in 1..{modes.n}; got {designed}")
    return PlacementProblem(
        modes=modes,
        candidates=candidates,
        law=_design_law(design, modes, int(designed)),
        designed_modes=int(designed),
        influence=candidates.modal_influence(modes),
    )


@dataclass(frozen=True, eq=False)
class Placement:
    """The result of a placement search (`place_actuators`).

    Attributes
    ----------
    count : int
        k, the number of actuators chosen.
    criterion : str
    best : tuple
        ``((names, score), ...)``, best first (up to `keep` sets).
    tried : int
        Sets scored by the search.
    seconds : float
        The search's own time (machine-dependent; not in the repr).
    method : {'exhaustive', 'greedy+swap'}
    combinations : int
        All sets of k among the candidates.
    single : pandas.Series
        Each candidate's score alone (for the panel map).
    """

    count: int
    criterion: str
    best: tuple[tuple[tuple[str, ...], float], ...]
    tried: int
    seconds: float = field(repr=False)
    method: str = "exhaustive"
    combinations: int = 0
    single: pd.Series | None = field(default=None, repr=False)

    @property
    def actuators(self) -> tuple[str, ...]:
        """The best set's candidate names."""
        return self.best[0][0]

    @property
    def score(self) -> float:
        """The best set's score."""
        return self.best[0][1]

    def to_pandas(self) -> pd.DataFrame:
        """The best sets as a `pandas.DataFrame` (rank, actuators, score)."""
        return pd.DataFrame(
            {
                "actuators": [", ".join(names) for names, _ in self.best],
                self.criterion: [score for _, score in self.best],
            },
            index=pd.RangeIndex(1, len(self.best) + 1, name="rank"),
        )

    def to_json(self) -> dict[str, Any]:
        """``{"count", "criterion", "best": [{"actuators", "score"}], "tried", "seconds", ...}``."""
        return {
            "count": self.count,
            "criterion": self.criterion,
            "best": [{"actuators": list(names), "score": score} for names, score in self.best],
            "tried": self.tried,
            "seconds": self.seconds,
            "method": self.method,
            "combinations": self.combinations,
        }

    def __repr__(self) -> str:
        return one_line(
            "Placement",
            [
                f"k={self.count}, {self.criterion} {fmt(self.score)}: "
                f"{short_names(self.actuators)}",
                f"{self.method}, {self.tried} of {self.combinations} sets tried",
            ],
        )

    def _repr_html_(self) -> str:
        rows = [
            ("count", str(self.count)),
            ("criterion", self.criterion),
            ("best", f"{short_names(self.actuators)} ({fmt(self.score)})"),
            ("search", f"{self.method}, {self.tried} of {self.combinations} sets"),
        ]
        return html_table(rows, caption="Placement")


def _losses(
    problem: PlacementProblem, sets: IntArray, criterion: str, reach_all: bool
) -> FloatArray:
    """Scores turned into losses (smaller is better); inf for a set that
    leaves a designed mode unreached when `reach_all`."""
    values = problem.scores(sets, criterion)
    losses = values if CRITERIA[criterion][0] == "min" else -values
    if reach_all:
        losses = np.where(problem.reaches_all(sets), losses, np.inf)
    return losses


class _Best:
    """The `keep` best distinct sets seen, by loss."""

    def __init__(self, keep: int) -> None:
        self.keep = keep
        self.seen: dict[tuple[int, ...], float] = {}

    def add(self, sets: IntArray, losses: FloatArray) -> None:
        order = np.argsort(losses, kind="stable")[: self.keep * 4]
        for index in order:
            key = tuple(sorted(int(i) for i in sets[index]))
            if key not in self.seen or losses[index] < self.seen[key]:
                self.seen[key] = float(losses[index])
        if len(self.seen) > 8 * self.keep:
            self.seen = dict(sorted(self.seen.items(), key=lambda item: item[1])[: self.keep])

    def top(self) -> list[_Ranked]:
        return sorted(self.seen.items(), key=lambda item: (item[1], item[0]))[: self.keep]


def _exhaustive(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    best: _Best,
    progress: ProgressLike,
    reach_all: bool,
) -> int:
    total = math.comb(problem.candidates.p, count)
    combinations = itertools.combinations(range(problem.candidates.p), count)
    chunk = max(1, min(50_000, _BATCH_ELEMENTS // max(count * count * 8, 1)))
    tried = 0
    progress("placement: every set", total=total, unit="set")
    while True:
        block = np.fromiter(
            itertools.chain.from_iterable(itertools.islice(combinations, chunk)), dtype=int
        ).reshape(-1, count)
        if not len(block):
            break
        best.add(block, _losses(problem, block, criterion, reach_all))
        tried += len(block)
        progress.advance(len(block))
    return tried


def _swap(
    problem: PlacementProblem, chosen: list[int], criterion: str, best: _Best, reach_all: bool
) -> int:
    """Swap refinement from `chosen`: the best improving swap of a member for
    a non-member, until none improves (every set scored goes to `best`).
    Returns the number of sets scored."""
    c, count, tried = problem.candidates.p, len(chosen), 0
    current = float(_losses(problem, np.array([chosen]), criterion, reach_all)[0])
    for _ in range(10 * count + 10):
        free = np.setdiff1d(np.arange(c), chosen)
        if not len(free):
            break
        sets = np.array(
            [
                [*chosen[:position], j, *chosen[position + 1 :]]
                for position in range(count)
                for j in free
            ]
        )
        losses = _losses(problem, sets, criterion, reach_all)
        best.add(sets, losses)
        tried += len(sets)
        index = int(np.argmin(losses))
        improves = (np.isinf(current) and np.isfinite(losses[index])) or losses[
            index
        ] < current - 1e-12 * max(abs(current), 1e-300)
        if not improves:
            break
        current, chosen = float(losses[index]), [int(i) for i in sets[index]]
    return tried


def _greedy_swap(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    best: _Best,
    progress: ProgressLike,
    reach_all: bool,
    restarts: int = RESTARTS,
) -> int:
    """Greedy, then swaps; then swaps from `restarts` seeded random sets."""
    c, tried = problem.candidates.p, 0
    chosen: list[int] = []
    progress("placement: greedy", total=count, unit="actuator")
    for _ in range(count):
        free = np.setdiff1d(np.arange(c), chosen)
        sets = np.column_stack([np.tile(chosen, (len(free), 1)), free]).astype(int)
        # partial sets are ranked by the criterion alone: they need not reach every mode yet
        losses = _losses(problem, sets, criterion, reach_all and len(chosen) + 1 == count)
        if not np.isfinite(losses).any():
            losses = _losses(problem, sets, criterion, False)
        if len(chosen) + 1 == count:  # only sets of `count` compete
            best.add(sets, losses)
        tried += len(sets)
        chosen.append(int(free[np.argmin(losses)]))
        progress.advance()
    progress("placement: swaps", total=restarts + 1, unit="start")
    generator = np.random.default_rng(0)
    starts = [chosen] + [
        [int(i) for i in generator.choice(c, count, replace=False)] for _ in range(restarts)
    ]
    for start in starts:
        tried += _swap(problem, start, criterion, best, reach_all) + 1
        progress.advance()
    return tried


def search_placement(
    problem: PlacementProblem,
    count: int,
    criterion: str = "realization",
    *,
    method: str = "auto",
    exhaustive_limit: int = 20000,
    keep: int = 5,
    reach_all: bool = True,
    progress: ProgressLike = QUIET,
) -> Placement:
    """The best sets of `count` candidates of a `PlacementProblem`.

    Parameters
    ----------
    problem : PlacementProblem
    count : int
        k, from 1 to the number of candidates.
    criterion : str
        One of `CRITERIA`.
    method : {'auto', 'exhaustive', 'greedy+swap'}
        'auto': exhaustive while ``C(c, k) <= exhaustive_limit``.
    exhaustive_limit : int
        The most combinations 'auto' searches exhaustively.
    keep : int
        How many of the best sets to return.
    reach_all : bool
        Only sets that reach every designed mode compete (default); a set
        that leaves one untouched cannot control it, whatever its score.
    progress : Progress, optional
        Shows the search's stages (`workbench.progress.Progress`); quiet by
        default.

    Returns
    -------
    Placement

    Raises
    ------
    UncontrollableError
        If `reach_all` and no set of `count` candidates reaches every
        designed mode.
    """
    _check_search(problem, count, criterion, method, exhaustive_limit, keep)
    c = problem.candidates.p
    count = int(count)
    total = math.comb(c, count)
    if method == "auto":
        method = "exhaustive" if total <= exhaustive_limit else "greedy+swap"
    start = time.perf_counter()
    best = _Best(keep)
    search = _exhaustive if method == "exhaustive" else _greedy_swap
    tried = search(problem, count, criterion, best, progress, reach_all)
    seconds = time.perf_counter() - start
    progress.close()
    return Placement(
        count=count,
        criterion=criterion,
        best=_ranked(problem, best, count, criterion, method, tried),
        tried=tried,
        seconds=seconds,
        method=method,
        combinations=total,
        single=problem.single_scores(criterion),
    )


def _check_search(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    method: str,
    exhaustive_limit: int,
    keep: int,
) -> None:
    """The arguments of `search_placement`, checked."""
    if not isinstance(problem, PlacementProblem):
        raise ArgumentTypeError(f"problem must be a PlacementProblem; got {type(problem).__name__}")
    _check_criterion(criterion)
    c = problem.candidates.p
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= c:
        raise ArgumentError(f"count must be an integer in 1..{c} (the candidates); got {count!r}")
    if method not in ("auto", "exhaustive", "greedy+swap"):
        raise ArgumentError(f"method must be 'auto', 'exhaustive' or 'greedy+swap'; got {method!r}")
    for name, value in (("exhaustive_limit", exhaustive_limit), ("keep", keep)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ArgumentError(f"{name} must be a positive integer; got {value!r}")


def _ranked(
    problem: PlacementProblem, best: _Best, count: int, criterion: str, method: str, tried: int
) -> tuple[tuple[tuple[str, ...], float], ...]:
    """The best sets found, by name, with their scores, best first; raises
    `UncontrollableError` if none reaches every designed mode."""
    if not any(math.isfinite(loss) for _, loss in best.top()):
        c = problem.candidates.p
        reached = problem.modes_reached()
        widest = int(np.argmax(reached))
        raise UncontrollableError(
            f"no set of {count} of the {c} candidates reaches every designed mode "
            f"(the {method} search scored {tried} sets; one candidate reaches at most "
            f"{reached[widest]} of the {problem.designed_modes}, {problem.names[widest]}); "
            "try more actuators, other candidates or fewer designed modes"
        )
    sign = 1.0 if CRITERIA[criterion][0] == "min" else -1.0
    return tuple(
        (tuple(problem.names[i] for i in key), sign * loss)
        for key, loss in best.top()
        if math.isfinite(loss)
    )


def _setting(design: Design, name: str, given: object) -> Any:
    """`given`, else the design's ``[placement]`` value, else `PlacementSpec`'s default."""
    if given is not None:
        return given
    _check_design(design)
    if design.placement is not None:
        return getattr(design.placement, name)
    return PlacementSpec.__dataclass_fields__[name].default


def place_actuators(
    design: Design,
    count: int | None = None,
    criterion: str | None = None,
    *,
    candidates: Actuators | None = None,
    designed_modes: int | None = None,
    method: str = "auto",
    exhaustive_limit: int | None = None,
    keep: int = 5,
    reach_all: bool = True,
    progress: ProgressLike = QUIET,
) -> Placement:
    """Choose `count` actuators among the design's candidates (see the module).

    Parameters
    ----------
    design : Design
        With a ``[placement]`` table, or `candidates`.
    count : int, optional
        Default ``[placement] count``.
    criterion : str, optional
        Default ``[placement] criterion`` ('realization').
    candidates : Actuators, optional
    designed_modes, method, exhaustive_limit, keep, reach_all, progress
        As `placement_problem` and `search_placement` (defaults from
        ``[placement]``).

    Returns
    -------
    Placement

    Examples
    --------
    >>> import workbench as wb
    >>> design = wb.load_design("designs/dual_spin_panels.toml")  # doctest: +SKIP
    >>> wb.place_actuators(design, 2, "gramian").actuators  # doctest: +SKIP
    ('Fz_16', 'Fyz_16')
    """
    reach_all, progress = check_flag(reach_all, "reach_all"), check_progress(progress)
    problem = placement_problem(design, candidates, designed_modes)
    return search_placement(
        problem,
        _setting(design, "count", count),
        _setting(design, "criterion", criterion),
        method=method,
        exhaustive_limit=_setting(design, "exhaustive_limit", exhaustive_limit),
        keep=keep,
        reach_all=reach_all,
        progress=progress,
    )


def placement_curve(
    design: Design,
    counts: Iterable[int] = range(1, 7),
    criterion: str | None = None,
    *,
    problem: PlacementProblem | None = None,
    exhaustive_limit: int | None = None,
    reach_all: bool = True,
) -> pd.DataFrame:
    """The best score against the number of actuators k (the paper's question).

    Parameters
    ----------
    design : Design
        With a ``[placement]`` table (its defaults), or `problem`.
    counts : iterable of int
        The values of k, increasing; those above the number of candidates
        are left out.
    criterion : str, optional
        Default ``[placement] criterion``.
    problem : PlacementProblem, optional
        Default `placement_problem` of `design`.
    exhaustive_limit, reach_all
        As `search_placement` (the limit's default from ``[placement]``).

    Returns
    -------
    pandas.DataFrame
        One row per k: the best set, its score, the method, sets tried, seconds
        (NaN and "none reaches every mode" for a k too small to reach them).
    """
    _check_design(design)
    reach_all = check_flag(reach_all, "reach_all")
    counts = integers_in_range(counts, "counts", 1, 10**6)
    optional_instance_of(problem, "problem", PlacementProblem)
    criterion = _check_criterion(_setting(design, "criterion", criterion))
    limit = _setting(design, "exhaustive_limit", exhaustive_limit)
    problem = placement_problem(design) if problem is None else problem
    rows = []
    for count in counts:
        if count > problem.candidates.p:
            break
        try:
            result = search_placement(
                problem,
                count,
                criterion,
                exhaustive_limit=limit,
                reach_all=reach_all,
            )
        except UncontrollableError:  # no set of this size reaches every designed mode
            rows.append(
                {"actuators (k)": count, criterion: np.nan, "best set": "none reaches every mode"}
            )
            continue
        rows.append(
            {
                "actuators (k)": count,
                criterion: result.score,
                "best set": ", ".join(result.actuators),
                "search": result.method,
                "sets tried": result.tried,
                "combinations": result.combinations,
                "seconds": result.seconds,
            }
        )
    return pd.DataFrame(rows).set_index("actuators (k)")


def evaluate_placement(
    design: Design, names: Iterable[str], *, problem: PlacementProblem | None = None
) -> pd.DataFrame:
    """Closed-loop results through one set: the realized modal law and LQR.

    The set's actuators (candidates by name) carry the design's modal
    damping law (realized by least squares on the designed modes) and an
    LQR design (``[comparison]`` weights), each run from the design's
    initial state over its horizon as in the comparison.

    Parameters
    ----------
    design : Design
        With ``[simulation]`` (and ``[comparison]`` weights, or defaults).
    names : iterable of str
        The set's candidates.
    problem : PlacementProblem, optional
        Default `placement_problem` of `design`.

    Returns
    -------
    pandas.DataFrame
        Rows ``modal_proportional`` and ``lqr``: settling time, energy,
        fuel, peak force / limit, max real part, realization residual and
        spillover; a design the set cannot make (uncontrollable, not
        stabilizable) has NaN and its reason in ``note``.
    """
    _check_design(design)
    names = check_names(names, "names", "candidate names")
    optional_instance_of(problem, "problem", PlacementProblem)
    problem = placement_problem(design) if problem is None else problem
    index = problem.indices(list(names))
    candidates = problem.candidates
    limits = candidates.limits
    actuators = Actuators(
        tuple(candidates.names[i] for i in index),
        candidates.influence[:, index],
        limits[index],
        None if candidates.units is None else tuple(candidates.units[i] for i in index),
    )
    if design.simulation is None:
        raise DesignFileError(f"{design.path}: evaluating a placement needs [simulation]")
    modes = problem.modes
    spec = settings(design, modes)
    x0 = np.asarray(design.simulation.initial_state, dtype=float)
    timepts = design.simulation.timepts()
    rows = []
    columns = [
        "settling time [s]",
        "control energy",
        "fuel",
        "peak force",
        "max real part",
        "realization residual",
        "spillover",
    ]
    makers = {
        "modal_proportional": lambda: realize(
            modes, actuators, problem.law, designed_modes=problem.designed_modes
        ),
        "lqr": lambda: design_lqr(
            modes.system, actuators, spec.state_weight, spec.control_weight, modes=modes
        ),
    }
    for name, make in makers.items():
        try:
            item = make()
            trajectory = item.respond(x0, timepts, spec.sample_time, spec.band)
            row = metrics_row(item, trajectory, actuators, 0.0)
            rows.append({"design": name, **{c: row[c] for c in columns}, "note": ""})
        except WorkbenchError as error:
            rows.append({"design": name, **dict.fromkeys(columns, np.nan), "note": str(error)})
    return pd.DataFrame(rows).set_index("design")
