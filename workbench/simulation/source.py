"""What `simulate` accepts besides a loop: a source of simulation cases by law name.

Kept apart from the simulation itself (and its python-control and pandas
imports), so that a design file can be read without them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..types import ArrayLike

if TYPE_CHECKING:
    from ..loops import ClosedLoop

__all__ = ["SimulationCase", "SimulationSource"]


@dataclass(frozen=True)
class SimulationCase:
    """What a `SimulationSource` hands `simulate`: a loop and its run's defaults.

    Attributes
    ----------
    loop : ClosedLoop
        The loop to simulate.
    x0 : ndarray or None
        Initial physical state (None: none given).
    timepts : ndarray or None
        Output times [s] (None: none given).
    band : float or ndarray or None
        The settling band (None: the law's own, or none).
    max_memory : int or None
        Limit on the trajectories' memory [bytes] (None: the default).
    """

    loop: ClosedLoop
    x0: ArrayLike | None
    timepts: ArrayLike | None
    band: ArrayLike | None
    max_memory: int | None


class SimulationSource(ABC):
    """What can be simulated by law name: a design with its ``[simulation]``.

    `simulate` accepts any `SimulationSource` instead of a `ClosedLoop`; it
    asks it for the loop of a law and the run's defaults.
    """

    @abstractmethod
    def simulation_case(
        self,
        law: str | None,
        *,
        x0: ArrayLike | None = None,
        timepts: ArrayLike | None = None,
        band: ArrayLike | None = None,
        max_memory: int | None = None,
    ) -> SimulationCase:
        """The loop of `law` and the run's settings, the given ones kept.

        Parameters
        ----------
        law : str or None
            A law's name (None: uncontrolled).
        x0, timepts, band : array_like, optional
            As given to `simulate` (None: the source's defaults).
        max_memory : int, optional
            As given to `simulate` (None: the source's limit).

        Returns
        -------
        SimulationCase
        """
