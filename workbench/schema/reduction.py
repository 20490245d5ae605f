"""``[reduction]``: a Craig-Bampton model of the plant, by the coordinates it keeps.

The reader only names what is kept (`ReductionSpec`): the model is computed
by `Design.reduction` when first needed. Every coordinate an actuator, a
placement candidate or a sensor acts on or reads is kept (`acted_on`), so
the actuators, read on the full plant, carry over to the reduced model as
they are (`restricted`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..display import listed
from ..io.reader import Reader
from ..limits import MAX_MEMORY
from ..plant import Actuators, GyroscopicSystem
from ..plant.coordinates import Coordinates
from ..plant.gyroscopic import DENSE_LIMIT
from ..plant.reduction import ReducedModel, craig_bampton, reduction_size_problem
from .specs import PlacementSpec

__all__ = ["ReductionSpec", "acted_on", "read_reduction", "restricted"]


@dataclass(frozen=True)
class ReductionSpec:
    """``[reduction]``: what a Craig-Bampton model of the plant keeps.

    Only names and counts: the model itself is computed by
    `Design.reduction`, once, when first needed.

    Attributes
    ----------
    retained : tuple of str
        The coordinates kept as they are, in the plant's order: those named
        in ``reduction.retain``, and every one an actuator, a placement
        candidate or a sensor acts on or reads.
    modes : int
        The number N of fixed-interface modes.
    max_memory : int
        The memory the reduction may take [bytes] (``[limits] memory_mb``).
    """

    retained: tuple[str, ...]
    modes: int
    max_memory: int = MAX_MEMORY

    @property
    def names(self) -> Coordinates:
        """The reduced model's coordinates: the retained ones, then ``cb1 .. cbN``."""
        return Coordinates(self.retained + tuple(f"cb{r}" for r in range(1, self.modes + 1)))

    def build(self, system: GyroscopicSystem) -> ReducedModel:
        """The Craig-Bampton model of `system` (`craig_bampton`).

        Parameters
        ----------
        system : GyroscopicSystem
            The full plant.

        Returns
        -------
        ReducedModel
        """
        return craig_bampton(system, self.retained, self.modes, max_memory=self.max_memory)


def read_reduction(
    reader: Reader,
    table: object,
    names: Coordinates,
    acted_on: set[str],
    max_memory: int = MAX_MEMORY,
) -> ReductionSpec:
    """``[reduction]``: the coordinates a Craig-Bampton model keeps, and its modes.

    The reduced plant's size is known here, before any work: a reduction
    whose plant would exceed `DENSE_LIMIT` coordinates, or that would need
    more than `max_memory`, is refused (`reduction_size_problem`).

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[reduction]`` table.
    names : Coordinates
        The full plant's coordinates.
    acted_on : set of str
        Coordinates the actuators, the placement candidates and the
        sensors act on or read: all retained.
    max_memory : int
        ``[limits] memory_mb`` [bytes].

    Returns
    -------
    ReductionSpec
    """
    reduction = reader.table(table, "reduction", required=("modes",), optional=("retain",))
    coordinates = names.coordinates

    def known(value: object, key: str) -> tuple[str, ...]:
        """Coordinate names of the plant (a string array at `key`)."""
        chosen = reader.strings(value, key)
        unknown = [name for name in chosen if name not in set(coordinates)]
        if unknown:
            raise reader.error(key, f"not coordinates of the plant: {listed(unknown, 5)}")
        return chosen

    retained = set(acted_on)
    if "retain" in reduction:
        retained.update(known(reduction["retain"], "reduction.retain"))
    if not retained:
        raise reader.error(
            "reduction",
            "nothing to retain: name coordinates in reduction.retain, or give actuators "
            "or observer sensors",
        )
    where = "reduction.retain, the actuators, placement candidates and sensors"
    if len(retained) >= DENSE_LIMIT:
        raise reader.error(
            "reduction",
            f"{len(retained)} retained coordinates ({where}): the reduced plant, with at least "
            f"one mode more, would exceed the {DENSE_LIMIT} coordinates its dense forms are "
            "built for",
        )
    order = {name: index for index, name in enumerate(coordinates)}
    modes = reader.integer(
        reduction["modes"], "reduction.modes", 1, max(1, names.n - len(retained) - 1)
    )
    problem = reduction_size_problem(names.n, len(retained), modes, max_memory)
    if problem is not None:
        larger = "" if len(retained) + modes > DENSE_LIMIT else ", or a larger [limits] memory_mb"
        raise reader.error(
            "reduction.modes",
            f"{problem}; the retained are those of {where} (fewer reduction.modes{larger})",
        )
    return ReductionSpec(tuple(sorted(retained, key=order.__getitem__)), modes, max_memory)


def acted_on(
    actuators: Actuators | None, placement: PlacementSpec | None, names: Coordinates
) -> set[str]:
    """The coordinates some actuator or placement candidate pushes on.

    Parameters
    ----------
    actuators : Actuators or None
        The design's actuators.
    placement : PlacementSpec or None
        Its placement candidates.
    names : Coordinates
        The coordinates their influence rows stand for.

    Returns
    -------
    set of str
    """
    names_: set[str] = set()
    for item in (actuators, None if placement is None else placement.candidates):
        if item is not None:
            rows = np.flatnonzero(np.any(np.asarray(item.influence) != 0, axis=1))
            names_.update(names.coordinates[j] for j in rows)
    return names_


def restricted(actuators: Actuators, full: Coordinates, names: Coordinates) -> Actuators:
    """`actuators` on the reduced model's coordinates `names`.

    A reduced model keeps every coordinate an actuator acts on, and its
    generalized forces are ``T^T Q``; with ``Q`` zero off the retained
    coordinates these are ``Q`` on them and zero on the ``cb`` ones.

    Parameters
    ----------
    actuators : Actuators
        On the full plant's coordinates `full`.
    full, names : Coordinates
        The full plant's and the reduced model's coordinates.

    Returns
    -------
    Actuators
    """
    influence = np.zeros((names.n, actuators.p))
    for row, name in enumerate(names.coordinates):
        if name in full.coordinates:
            influence[row] = actuators.influence[full.coordinates.index(name)]
    return Actuators(actuators.names, influence, actuators.limits, actuators.units)
