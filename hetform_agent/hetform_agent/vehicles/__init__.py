"""Vehicle models: each kind's physical plant (Appendix) and generic form (1).

``make_vehicle(kind, params)`` builds a validated model from a named parameter set
(``PARAMETER_SETS``) or a mapping of parameter names to values.
"""
from __future__ import annotations

from typing import Mapping

from .base import Disturbance, Finding, State, Vehicle, VehicleParameterError
from .diff_drive import DiffDrive
from .parameter_sets import PARAMETER_SETS
from .pvtol import Pvtol
from .vessel_coupled import VesselCoupled
from .vessel_diagonal import VesselDiagonal

VEHICLE_KINDS: dict[str, type[Vehicle]] = {
    cls.kind: cls for cls in (VesselDiagonal, VesselCoupled, DiffDrive, Pvtol)
}
"""Kind name -> model class."""


def make_vehicle(kind: str, params: str | Mapping[str, float]) -> Vehicle:
    """A validated vehicle model of the given kind.

    :param kind: one of ``VEHICLE_KINDS``.
    :param params: a ``PARAMETER_SETS`` name for this kind, or parameter name -> value.
    :returns: the model.
    :raises VehicleParameterError: unknown kind or set, unknown or missing parameter names,
        or values that are not finite or physically impossible.
    """
    cls = VEHICLE_KINDS.get(kind)
    if cls is None:
        raise VehicleParameterError(
            f"unknown vehicle kind {kind!r}; known kinds: {', '.join(sorted(VEHICLE_KINDS))}")
    if isinstance(params, str):
        entry = PARAMETER_SETS.get(params)
        if entry is None:
            raise VehicleParameterError(
                f"unknown parameter set {params!r}; known sets: {', '.join(sorted(PARAMETER_SETS))}")
        set_kind, values = entry
        if set_kind != kind:
            raise VehicleParameterError(f"parameter set {params!r} is for {set_kind}, not {kind}")
        params = values
    names = cls.parameter_names()
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise VehicleParameterError(
            f"{kind}: unknown parameter(s) {', '.join(unknown)}; expected {', '.join(names)}")
    missing = [name for name in cls.required_parameter_names() if name not in params]
    if missing:
        raise VehicleParameterError(f"{kind}: missing parameter(s) {', '.join(missing)}")
    return cls(**dict(params))


__all__ = [
    "DiffDrive", "Disturbance", "Finding", "PARAMETER_SETS", "Pvtol", "State", "VEHICLE_KINDS",
    "Vehicle", "VehicleParameterError", "VesselCoupled", "VesselDiagonal", "make_vehicle",
]
