"""HOLD: bring the own vehicle to rest actively, with no neighbor to follow (docs/faults.md).

With no neighbor there is no formation error to regulate, but zero input is no stop: the
robot model is frictionless and coasts, a vessel only drifts down through its damping. The
rest manoeuvre cancels the model's own terms of form (1) and drives surge and yaw rate to zero,

    tau1 = -f_x - k1 sat(v_x),    tau2 = (-f_omega - k2 sat(omega)) / a_omega,

so that v_x' = -k1 sat(v_x) and omega' = -k2 sat(omega) up to the disturbance: the same
sliding-mode form as Remark 3's u1 = -k1 sat(z1) and Eq. (21)'s u2, with z replaced by the
velocities. Sway then decays through the vessel's damping or the robot's constraint
v_y = d omega. The caller's actuator limits clip the result (the decay is then slower, never
reversed). This is no hover controller for a PVTOL.
"""
from __future__ import annotations

from .laws import sat
from .vehicles import Vehicle


def rest_inputs(vehicle: Vehicle, v_x: float, v_y: float, omega: float, heading: float, k1: float, k2: float,
                phi: float) -> tuple[float, float]:
    """Generic inputs (tau1, tau2) of model (1) that bring v_x and omega to zero (HOLD).

    :param vehicle: the own vehicle model (form (1) terms f_x, f_omega and a_omega).
    :param v_x: body surge velocity [m/s].
    :param v_y: body sway velocity [m/s].
    :param omega: yaw rate [rad/s].
    :param heading: world heading [rad] (only the PVTOL's terms depend on it).
    :param k1: surge gain (as in Remark 3's u1).
    :param k2: yaw gain (as in Eq. (21)).
    :param phi: boundary layer of sat = tanh(./phi).
    :returns: (tau1, tau2) before actuator limits.
    """
    f_x, _, f_omega = vehicle.generic_terms(v_x, v_y, omega, heading)
    return -f_x - k1 * sat(v_x, phi), (-f_omega - k2 * sat(omega, phi)) / vehicle.a_omega
