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
`RESTARTS` seeded random sets (a swap search can stop at a local optimum);
``method="greedy"`` is the greedy part alone.

Before it starts, a search counts the sets it will score (`SearchEstimate`):
``C(c, k)`` exhaustively; ``sum_{i<k} (c - i)`` greedily (sets of i + 1);
greedy + swap adds, per start (the greedy set and `RESTARTS` random ones),
the start itself and about ``k + 1`` passes of ``k (c - k)`` swaps (a start
lies about k swaps from its local optimum; the last pass improves nothing);
and every search scores the c single candidates. Each set counts by what
scoring it costs against a reference set, a 16 x 16 gramian (256 units;
a cheaper set counts 1): ``2 (16 + k (k + r / 4))`` units for the
realization residual, ``16 + k r / 8`` for the reach, ``(2r)^2 (1 + k / 32)``
for the gramian and ``8 n^2 (1 + n / 32)`` for the largest real part (an
eigenvalue problem of order 2n). A search whose count exceeds its limit
(``[limits] placement_sets``, `MAX_PLACEMENT_SETS` by default; ``max_sets``)
is refused before it starts, with the count and a cheaper route; one that
runs on far past it (more swap passes than estimated: past the limit and
twice its estimate) is stopped there.
"""

import itertools
import math
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from ..checks import check_flag, check_names, optional_instance_of, read_only
from ..designs import Design
from ..display import clip, fmt, html_table, one_line, short_names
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
from ..schema.placement import MAX_PLACEMENT_SETS, PLACEMENT_METHODS
from ..types import ArrayLike, BoolArray, FloatArray, IntArray
from .comparison import first_law, metrics_row, settings

__all__ = [
    "CRITERIA",
    "Placement",
    "PlacementProblem",
    "SearchEstimate",
    "evaluate_placement",
    "place_actuators",
    "placement_curve",
    "placement_estimate",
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

#: Units of arithmetic of the reference set (a 16 x 16 gramian): a set that
#: costs more counts as several against ``[limits] placement_sets``.
REFERENCE_WORK = 256.0

#: Sets counted beyond this are counted as this many (C(c, k) can have
#: hundreds of digits).
_SETS_CAP = 10**18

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
    if not isinstance(criterion, str) or criterion not in CRITERIA:
        raise ArgumentError(
            f"criterion must be one of {', '.join(CRITERIA)}; got {clip(repr(criterion))}"
        )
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
    max_sets : int
        The most sets (counted by their cost) a search on it may score
        (``[limits] placement_sets``; see the module).
    """

    modes: ModalBasis = field(repr=False)
    candidates: Actuators = field(repr=False)
    law: ModalDamping = field(repr=False)
    designed_modes: int
    influence: FloatArray = field(repr=False)
    max_sets: int = field(default=MAX_PLACEMENT_SETS, repr=False)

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


def _dimensions(
    design: Design, candidates: Actuators | None, designed_modes: int | None
) -> tuple[Actuators, int]:
    """The candidates (``[placement]``'s by default) and the designed modes,
    checked against the candidates' coordinates before any modal analysis."""
    _check_design(design)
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
    if designed_modes is None:
        designed_modes = spec.designed_modes if spec is not None else None
    designed = candidates.n if designed_modes is None else designed_modes
    if isinstance(designed, bool) or not isinstance(designed, (int, np.integer)):
        raise ArgumentTypeError(f"designed_modes must be an integer; got {clip(repr(designed))}")
    if not 1 <= designed <= candidates.n:
        raise ArgumentError(f"designed_modes must be in 1..{candidates.n}; got {designed}")
    return candidates, int(designed)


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
        Its searches limited by the design's ``[limits] placement_sets``.
    """
    optional_instance_of(modes, "modes", ModalBasis, "a ModalBasis (design.modes()) or None")
    candidates, designed = _dimensions(design, candidates, designed_modes)
    modes = design.modes() if modes is None else modes
    if candidates.n != modes.n:
        raise ArgumentError(
            f"candidates act on {candidates.n} coordinates; the plant has {modes.n}"
        )
    return PlacementProblem(
        modes=modes,
        candidates=candidates,
        law=_design_law(design, modes, designed),
        designed_modes=designed,
        influence=candidates.modal_influence(modes),
        max_sets=design.max_placement_sets,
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


def _weight(criterion: str, size: int, designed_modes: int, coordinates: int) -> float:
    """What scoring one set of `size` costs, in reference sets (at least 1; the module)."""
    rows = 2 * designed_modes
    units = {
        "realization": 2.0 * (16 + size * (size + rows / 8)),
        "reach": 16.0 + size * designed_modes / 8,
        "gramian": rows * rows * (1.0 + size / 32),
        "max_real_part": 8.0 * coordinates**2 * (1.0 + coordinates / 32),
    }[criterion]
    return max(1.0, units / REFERENCE_WORK)


def _amount(value: float) -> str:
    """A count for messages: ``"33,531"``, ``"2.55e+08"``."""
    if value >= 1e15:
        return "more than 1e15"
    return f"{round(value):,}" if value < 1e6 else f"{value:.3g}"


@dataclass(frozen=True)
class SearchEstimate:
    """The sets placement searches will score, counted before they start.

    `placement_estimate` makes one for a design; `search_placement` and
    `placement_curve` check theirs (`check`) before anything is scored.

    Attributes
    ----------
    candidates : int
        c, the number of candidates.
    counts : tuple of int
        k of each search (a curve: one per k).
    criterion : str
    designed_modes : int
        r.
    coordinates : int
        n, the plant's (the largest real part's eigenvalue problem is 2n).
    method : str
        As `search_placement` ('auto' resolves per count: `route`).
    exhaustive_limit : int
    label : str
        The searches, for messages (``"choosing 4 of 56 candidates"``).
    """

    candidates: int
    counts: tuple[int, ...]
    criterion: str
    designed_modes: int
    coordinates: int
    method: str = "auto"
    exhaustive_limit: int = 20000
    label: str = ""

    def route(self, count: int) -> str:
        """The route a search of `count` takes ('auto' resolved).

        Parameters
        ----------
        count : int
            k.

        Returns
        -------
        str
            'exhaustive', 'greedy+swap' or 'greedy'.
        """
        if self.method != "auto":
            return self.method
        combinations = math.comb(self.candidates, count)
        return "exhaustive" if combinations <= self.exhaustive_limit else "greedy+swap"

    def _parts(self, count: int, route: str) -> Iterator[tuple[int, int]]:
        """``(sets, size)``: what a search of `count` by `route` scores."""
        c = self.candidates
        yield c, 1  # the single candidates' scores
        if route == "exhaustive":
            yield min(math.comb(c, count), _SETS_CAP), count
            return
        for chosen in range(count):  # greedy: every free candidate added to the set so far
            yield c - chosen, chosen + 1
        if route == "greedy+swap":
            passes = count + 1 if count < c else 0
            yield (RESTARTS + 1) * (1 + passes * count * (c - count)), count

    def weight(self, size: int) -> float:
        """What one set of `size` counts against the limit (at least 1; the module).

        Parameters
        ----------
        size : int
            Its number of candidates.

        Returns
        -------
        float
        """
        return _weight(self.criterion, size, self.designed_modes, self.coordinates)

    def _totals(self, counts: Sequence[int]) -> tuple[int, float]:
        sets, work = 0, 0.0
        for count in counts:
            for number, size in self._parts(count, self.route(count)):
                sets = min(sets + number, _SETS_CAP)
                work += float(number) * self.weight(size)
        return sets, work

    @property
    def sets(self) -> int:
        """The sets the searches score (about, but for exhaustive ones)."""
        return self._totals(self.counts)[0]

    @property
    def work(self) -> float:
        """The same sets, each counted by its cost: what the limit counts."""
        return self._totals(self.counts)[1]

    def check(self, max_sets: int) -> None:
        """Refuse the searches if they would count more than `max_sets`.

        Parameters
        ----------
        max_sets : int
            The limit (``[limits] placement_sets``).

        Raises
        ------
        ResourceLimitError
            With the count, the limit and a cheaper route.
        """
        sets, work = self._totals(self.counts)
        if work <= max_sets:
            return
        routes = sorted({self.route(count) for count in self.counts})
        largest = max(self.counts)
        about = "" if routes == ["exhaustive"] else "about "
        weighted = ""
        if work > 1.01 * sets:
            what = (
                f"on a plant of n = {self.coordinates}"
                if self.criterion == "max_real_part"
                else f"of {largest} on {self.designed_modes} designed modes"
            )
            weighted = (
                f" ({_amount(work)} counted by their cost: a set {what} counts "
                f"{self.weight(largest):.3g})"
            )
        raise ResourceLimitError(
            f"placement: {self.label or 'the search'} by {' and '.join(routes)} "
            f"({self.criterion}) would score {about}{_amount(sets)} sets{weighted}; the limit "
            f"is {max_sets:,} ([limits] placement_sets; max_sets= in the API): "
            f"{self._advice(max_sets, routes)}, or raise the limit"
        )

    def _advice(self, max_sets: int, routes: list[str]) -> str:
        """What would fit under `max_sets`."""
        largest = max(self.counts)
        if len(self.counts) > 1:
            # a command's search of its count beside the curve repeats the largest
            extra = self.counts.count(largest) - 1
            fits = [
                k
                for k in range(1, largest + 1)
                if self._totals([count for count in self.counts if count <= k] + [k] * extra)[1]
                <= max_sets
            ]
            more = f" (up to {fits[-1]} fits)" if fits else ""
            return f"a smaller count{more}, fewer candidates, a smaller exhaustive_limit"
        count = self.counts[0]
        if routes == ["exhaustive"]:
            cheaper = self._route_work(count, "greedy+swap")
            return (
                f"greedy + swap (about {cheaper}: a smaller [placement] "
                'exhaustive_limit, or method = "greedy+swap")'
            )
        if routes == ["greedy+swap"]:
            cheaper = self._route_work(count, "greedy")
            return (
                f"fewer actuators (count), fewer candidates, greedy alone without swaps "
                f'(method = "greedy": about {cheaper})'
            )
        return "fewer actuators (count), fewer candidates"

    def _route_work(self, count: int, route: str) -> str:
        """The sets a search of `count` by `route` scores, for messages."""
        parts = list(self._parts(count, route))
        sets = sum(number for number, _ in parts)
        work = sum(float(number) * self.weight(size) for number, size in parts)
        weighted = f", {_amount(work)} counted by cost" if work > 1.01 * sets else ""
        return f"{_amount(sets)} sets{weighted}"


class _Meter:
    """Counts the sets a search scores: in its progress, and against its limit.

    A search that takes far more swap passes than estimated is stopped once
    it passes both the limit and twice its estimate (whichever is larger).
    """

    def __init__(self, estimate: SearchEstimate, max_sets: int, progress: ProgressLike) -> None:
        self.estimate, self.max_sets, self.progress = estimate, max_sets, progress
        self.stop = max(float(max_sets), 2.0 * estimate.work)
        self.sets, self.work = 0, 0.0

    def __call__(self, sets: int, size: int) -> None:
        self.sets += sets
        self.work += sets * self.estimate.weight(size)
        if self.work > self.stop:
            raise ResourceLimitError(
                f"placement: {self.estimate.label or 'the search'} passed "
                f"{_amount(self.stop)} sets (counted by their cost) after scoring "
                f"{self.sets:,}, far beyond its estimate of {_amount(self.estimate.work)}; "
                f"the limit is {self.max_sets:,} ([limits] placement_sets; max_sets= in the "
                "API): fewer actuators or candidates, or raise the limit"
            )
        self.progress.advance(sets)


def _losses(
    problem: PlacementProblem, sets: IntArray, criterion: str, reach_all: bool, meter: _Meter
) -> tuple[FloatArray, FloatArray]:
    """Scores turned into losses (smaller is better), twice: as they are, and
    inf for a set that leaves a designed mode unreached when `reach_all`."""
    meter(len(sets), sets.shape[1])
    values = problem.scores(sets, criterion)
    losses = values if CRITERIA[criterion][0] == "min" else -values
    if not reach_all:
        return losses, losses
    return losses, np.where(problem.reaches_all(sets), losses, np.inf)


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
    meter: _Meter,
    reach_all: bool,
) -> int:
    combinations = itertools.combinations(range(problem.candidates.p), count)
    chunk = max(1, min(50_000, _BATCH_ELEMENTS // max(count * count * 8, 1)))
    tried = 0
    while True:
        block = np.fromiter(
            itertools.chain.from_iterable(itertools.islice(combinations, chunk)), dtype=int
        ).reshape(-1, count)
        if not len(block):
            break
        best.add(block, _losses(problem, block, criterion, reach_all, meter)[1])
        tried += len(block)
    return tried


def _swap(
    problem: PlacementProblem,
    chosen: list[int],
    criterion: str,
    best: _Best,
    reach_all: bool,
    meter: _Meter,
) -> int:
    """Swap refinement from `chosen`: the best improving swap of a member for
    a non-member, until none improves (every set scored goes to `best`).
    Returns the number of sets scored."""
    c, count, tried = problem.candidates.p, len(chosen), 0
    current = float(_losses(problem, np.array([chosen]), criterion, reach_all, meter)[1][0])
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
        losses = _losses(problem, sets, criterion, reach_all, meter)[1]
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


def _greedy(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    best: _Best,
    meter: _Meter,
    reach_all: bool,
) -> tuple[list[int], int]:
    """Add the best candidate `count` times; the set and the sets scored."""
    c, tried = problem.candidates.p, 0
    chosen: list[int] = []
    for _ in range(count):
        free = np.setdiff1d(np.arange(c), chosen)
        sets = np.column_stack([np.tile(chosen, (len(free), 1)), free]).astype(int)
        # partial sets are ranked by the criterion alone: they need not reach every mode yet
        plain, reaching = _losses(
            problem, sets, criterion, reach_all and len(chosen) + 1 == count, meter
        )
        losses = reaching if np.isfinite(reaching).any() else plain
        if len(chosen) + 1 == count:  # only sets of `count` compete
            best.add(sets, reaching)
        tried += len(sets)
        chosen.append(int(free[np.argmin(losses)]))
    return chosen, tried


def _greedy_swap(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    best: _Best,
    meter: _Meter,
    reach_all: bool,
    restarts: int = RESTARTS,
) -> int:
    """Greedy, then swaps; then swaps from `restarts` seeded random sets."""
    c = problem.candidates.p
    chosen, tried = _greedy(problem, count, criterion, best, meter, reach_all)
    generator = np.random.default_rng(0)
    starts = [chosen] + [
        [int(i) for i in generator.choice(c, count, replace=False)] for _ in range(restarts)
    ]
    for start in starts:
        tried += _swap(problem, start, criterion, best, reach_all, meter) + 1
    return tried


def _greedy_only(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    best: _Best,
    meter: _Meter,
    reach_all: bool,
) -> int:
    return _greedy(problem, count, criterion, best, meter, reach_all)[1]


_SEARCHES = {"exhaustive": _exhaustive, "greedy+swap": _greedy_swap, "greedy": _greedy_only}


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
    max_sets: int | None = None,
) -> Placement:
    """The best sets of `count` candidates of a `PlacementProblem`.

    Parameters
    ----------
    problem : PlacementProblem
    count : int
        k, from 1 to the number of candidates.
    criterion : str
        One of `CRITERIA`.
    method : {'auto', 'exhaustive', 'greedy+swap', 'greedy'}
        'auto': exhaustive while ``C(c, k) <= exhaustive_limit``, else
        greedy + swap; 'greedy': the greedy sets alone, no swap refinement.
    exhaustive_limit : int
        The most combinations 'auto' searches exhaustively.
    keep : int
        How many of the best sets to return (at most 1000).
    reach_all : bool
        Only sets that reach every designed mode compete (default); a set
        that leaves one untouched cannot control it, whatever its score.
    progress : Progress, optional
        Shows the estimate and the sets scored (`workbench.progress.Progress`);
        quiet by default.
    max_sets : int, optional
        The most sets the search may score, each counted by its cost (the
        module); default `problem.max_sets` (``[limits] placement_sets``).

    Returns
    -------
    Placement

    Raises
    ------
    ResourceLimitError
        Before anything is scored, if the search would score more than
        `max_sets` (`SearchEstimate`); or when it passes it.
    UncontrollableError
        If `reach_all` and no set of `count` candidates reaches every
        designed mode.
    """
    if not isinstance(problem, PlacementProblem):
        raise ArgumentTypeError(f"problem must be a PlacementProblem; got {type(problem).__name__}")
    c = problem.candidates.p
    limit = problem.max_sets if max_sets is None else max_sets
    _check_search(c, count, criterion, method, exhaustive_limit)
    _check_options(keep, reach_all, limit, progress)
    count = int(count)
    estimate = SearchEstimate(
        c,
        (count,),
        criterion,
        problem.designed_modes,
        problem.modes.n,
        method,
        exhaustive_limit,
        f"choosing {count} of {c} candidates",
    )
    estimate.check(limit)
    meter = _Meter(estimate, limit, progress)
    route = estimate.route(count)
    progress(
        f"placement: {route}, about {_amount(estimate.sets)} sets to evaluate",
        total=estimate.sets,
        unit="set",
    )
    result = _search(problem, count, criterion, route, keep, reach_all, meter)
    progress.close()
    return result


def _search(
    problem: PlacementProblem,
    count: int,
    criterion: str,
    route: str,
    keep: int,
    reach_all: bool,
    meter: _Meter,
) -> Placement:
    """One search by `route`, its sets counted by `meter`."""
    start = time.perf_counter()
    best = _Best(keep)
    tried = _SEARCHES[route](problem, count, criterion, best, meter, reach_all)
    seconds = time.perf_counter() - start
    meter(problem.candidates.p, 1)
    single = problem.single_scores(criterion)
    return Placement(
        count=count,
        criterion=criterion,
        best=_ranked(problem, best, count, criterion, route, tried),
        tried=tried,
        seconds=seconds,
        method=route,
        combinations=math.comb(problem.candidates.p, count),
        single=single,
    )


def _check_search(c: int, count: int, criterion: str, method: str, exhaustive_limit: int) -> None:
    """The count, criterion and route of a search among `c` candidates, checked."""
    _check_criterion(criterion)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= c:
        raise ArgumentError(
            f"count must be an integer in 1..{c} (the candidates); got {clip(repr(count))}"
        )
    if not isinstance(method, str) or method not in PLACEMENT_METHODS:
        raise ArgumentError(
            f"method must be one of {', '.join(map(repr, PLACEMENT_METHODS))}; "
            f"got {clip(repr(method))}"
        )
    _check_positive("exhaustive_limit", exhaustive_limit)


def _check_positive(name: str, value: object, high: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ArgumentError(f"{name} must be a positive integer; got {clip(repr(value))}")
    if high is not None and value > high:
        raise ArgumentError(f"{name} must be at most {high}; got {value}")


def _check_options(keep: int, reach_all: bool, max_sets: int, progress: ProgressLike) -> None:
    """The options of a search, checked."""
    _check_positive("keep", keep, 1000)
    _check_positive("max_sets", max_sets)
    if not isinstance(reach_all, (bool, np.bool_)):
        raise ArgumentTypeError(f"reach_all must be True or False; got {clip(repr(reach_all))}")
    if not all(
        callable(getattr(progress, name, None)) for name in ("__call__", "advance", "close")
    ):
        raise ArgumentTypeError(
            "progress must be a workbench.progress.Progress (or QUIET); "
            f"got {type(progress).__name__}"
        )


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


def _limit(design: Design, max_sets: int | None) -> int:
    _check_design(design)
    return design.max_placement_sets if max_sets is None else max_sets


def placement_estimate(
    design: Design,
    counts: int | Iterable[int] | None = None,
    criterion: str | None = None,
    *,
    candidates: Actuators | None = None,
    designed_modes: int | None = None,
    method: str | None = None,
    exhaustive_limit: int | None = None,
) -> SearchEstimate:
    """The sets the searches of `counts` actuators would score, before any work.

    Nothing is computed: the count needs only the numbers of candidates,
    coordinates and designed modes (no modal analysis).

    Parameters
    ----------
    design : Design
        With a ``[placement]`` table, or `candidates`.
    counts : int or iterable of int, optional
        One search, or several (a curve); default ``[placement] count``.
    criterion : str, optional
        Default ``[placement] criterion``.
    candidates : Actuators, optional
    designed_modes, method, exhaustive_limit
        As `place_actuators` (defaults from ``[placement]``).

    Returns
    -------
    SearchEstimate
        Its ``check(design.max_placement_sets)`` refuses what the searches
        would refuse.
    """
    candidates, designed = _dimensions(design, candidates, designed_modes)
    criterion = _check_criterion(_setting(design, "criterion", criterion))
    method = _setting(design, "method", method)
    limit = _setting(design, "exhaustive_limit", exhaustive_limit)
    c = candidates.p
    given = _setting(design, "count", counts)
    several = isinstance(given, Iterable) and not isinstance(given, (str, bytes))
    chosen = tuple(given) if several else (given,)
    if not chosen:
        raise ArgumentError("counts must hold at least one count")
    for count in chosen:
        _check_search(c, count, criterion, method, limit)
    return SearchEstimate(
        c,
        tuple(int(k) for k in chosen),
        criterion,
        designed,
        candidates.n,
        method,
        limit,
        f"choosing {chosen[0]} of {c} candidates"
        if len(chosen) == 1
        else f"{len(chosen)} searches of {min(chosen)}..{max(chosen)} among {c} candidates",
    )


def place_actuators(
    design: Design,
    count: int | None = None,
    criterion: str | None = None,
    *,
    candidates: Actuators | None = None,
    designed_modes: int | None = None,
    method: str | None = None,
    exhaustive_limit: int | None = None,
    keep: int = 5,
    reach_all: bool = True,
    progress: ProgressLike = QUIET,
    max_sets: int | None = None,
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
    max_sets : int, optional
        The most sets the search may score (counted by cost, the module);
        default ``[limits] placement_sets``. Checked before the modal
        analysis.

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
    limit = _limit(design, max_sets)
    if isinstance(count, Iterable):
        raise ArgumentTypeError(f"count must be an integer; got {type(count).__name__}")
    estimate = placement_estimate(
        design,
        count,
        criterion,
        candidates=candidates,
        designed_modes=designed_modes,
        method=method,
        exhaustive_limit=exhaustive_limit,
    )
    _check_options(keep, reach_all, limit, progress)
    estimate.check(limit)
    problem = placement_problem(design, candidates, designed_modes)
    return search_placement(
        problem,
        estimate.counts[0],
        estimate.criterion,
        method=estimate.method,
        exhaustive_limit=estimate.exhaustive_limit,
        keep=keep,
        reach_all=reach_all,
        progress=progress,
        max_sets=limit,
    )


def _curve_counts(counts: Iterable[int], c: int) -> tuple[int, ...]:
    """`counts` up to `c` (the candidates), checked to be increasing positive
    integers; read no further than the first one above `c`."""
    if isinstance(counts, (str, bytes)) or not isinstance(counts, Iterable):
        raise ArgumentTypeError(
            f"counts must be an iterable of integers (range(1, 7)); got {type(counts).__name__}"
        )
    chosen: list[int] = []
    for count in counts:
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ArgumentError(f"counts must be positive integers; got {clip(repr(count))}")
        if chosen and count <= chosen[-1]:
            raise ArgumentError(f"counts must increase; got {count} after {chosen[-1]}")
        if count > c:
            break
        chosen.append(int(count))
    return tuple(chosen)


def placement_curve(
    design: Design,
    counts: Iterable[int] = range(1, 7),
    criterion: str | None = None,
    *,
    problem: PlacementProblem | None = None,
    method: str | None = None,
    exhaustive_limit: int | None = None,
    reach_all: bool = True,
    progress: ProgressLike = QUIET,
    max_sets: int | None = None,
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
    method, exhaustive_limit, reach_all, progress
        As `search_placement` (the route and the limit default from
        ``[placement]``).
    max_sets : int, optional
        The most sets the whole curve may score (counted by cost, the
        module); default the problem's (``[limits] placement_sets``).
        Checked before anything is computed.

    Returns
    -------
    pandas.DataFrame
        One row per k: the best set, its score, the method, sets tried, seconds
        (NaN and "none reaches every mode" for a k too small to reach them);
        no rows if no k is within the candidates.
    """
    _check_design(design)
    reach_all = check_flag(reach_all, "reach_all")
    optional_instance_of(problem, "problem", PlacementProblem)
    criterion = _check_criterion(_setting(design, "criterion", criterion))
    method = _setting(design, "method", method)
    limit_e = _setting(design, "exhaustive_limit", exhaustive_limit)
    if problem is None:
        candidates, designed = _dimensions(design, None, None)
        default = design.max_placement_sets
    elif isinstance(problem, PlacementProblem):
        candidates, designed, default = problem.candidates, problem.designed_modes, problem.max_sets
    else:
        raise ArgumentTypeError(f"problem must be a PlacementProblem; got {type(problem).__name__}")
    limit = default if max_sets is None else max_sets
    c = candidates.p
    chosen = _curve_counts(counts, c)
    _check_search(c, 1, criterion, method, limit_e)
    _check_options(5, reach_all, limit, progress)
    columns = [criterion, "best set", "search", "sets tried", "combinations", "seconds"]
    if not chosen:
        return pd.DataFrame(columns=columns, index=pd.Index([], name="actuators (k)"))
    span = f"k = {chosen[0]}..{chosen[-1]}"
    estimate = SearchEstimate(
        c,
        chosen,
        criterion,
        designed,
        candidates.n,
        method,
        limit_e,
        f"the curve for {span} of {c} candidates",
    )
    estimate.check(limit)
    problem = placement_problem(design) if problem is None else problem
    meter = _Meter(estimate, limit, progress)
    progress(
        f"placement: curve for {span}, about {_amount(estimate.sets)} sets to evaluate",
        total=estimate.sets,
        unit="set",
    )
    rows = []
    for count in chosen:
        try:
            result = _search(problem, count, criterion, estimate.route(count), 5, reach_all, meter)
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
    progress.close()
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
