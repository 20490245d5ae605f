"""The names of a plant's coordinates and the signals derived from them.

A `Coordinates` value is what the design-file readers check names against
(actuators, sensors, report signals) without the plant's matrices: a
reduced model's coordinates are known from its ``[reduction]`` table before
the reduction is computed.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Coordinates"]


@dataclass(frozen=True)
class Coordinates:
    """The generalized coordinates' names and units, and the signal names.

    Attributes
    ----------
    coordinates : tuple of str
        The n coordinate names.
    units : tuple of str or None
        The unit of each coordinate, or None if unknown.
    """

    coordinates: tuple[str, ...]
    units: tuple[str, ...] | None = None

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state ``x = [q'; q]``: ``<q>_dot`` then ``<q>``."""
        return tuple(f"{c}_dot" for c in self.coordinates) + self.coordinates

    @property
    def force_names(self) -> tuple[str, ...]:
        """Names of the generalized forces Q, ``Q_<q>``."""
        return tuple(f"Q_{c}" for c in self.coordinates)

    @property
    def generalized_input_names(self) -> tuple[str, ...]:
        """Names of the 2n generalized input U of Eq. (14), ``U_<state>``."""
        return tuple(f"U_{s}" for s in self.state_names)

    def unit_of(self, name: str) -> str | None:
        """The unit of a coordinate or state name, or None if unknown.

        A velocity ``<q>_dot`` has the coordinate's unit per second.

        Parameters
        ----------
        name : str
            A coordinate or state name.

        Returns
        -------
        str or None
        """
        rate = name.endswith("_dot")
        base = name[:-4] if rate else name
        if self.units is None or base not in self.coordinates:
            return None
        unit = self.units[self.coordinates.index(base)]
        if not rate:
            return unit
        return "1/s" if unit == "-" else f"{unit}/s"
