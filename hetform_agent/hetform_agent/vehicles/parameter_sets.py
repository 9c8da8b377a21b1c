"""Named vehicle parameter sets: the paper's Sec. 6 (Eqs. (29)-(31), the PVTOL of Example 2)
and a coupled-mass model ship (see ``vessel_coupled`` for where its numbers come from).
"""
from __future__ import annotations

PARAMETER_SETS: dict[str, tuple[str, dict[str, float]]] = {
    "eq29": ("vessel_diagonal", {"m11": 1.412, "m22": 1.982, "m33": 0.354,
                                 "d11": 3.436, "d22": 12.99, "d33": 0.864,
                                 "alpha11": 1.0, "alpha22": 1.0, "alpha33": 1.0}),
    "eq30": ("vessel_diagonal", {"m11": 1.317, "m22": 3.832, "m33": 0.926,
                                 "d11": 5.252, "d22": 14.138, "d33": 2.262,
                                 "alpha11": 1.510, "alpha22": 1.747, "alpha33": 1.592}),
    "eq31": ("diff_drive", {"m": 3.0, "I": 0.025, "J": 6e-6, "a": 0.33, "d": 0.08, "r": 0.05}),
    "pvtol_example2": ("pvtol", {"m": 1.0, "I": 0.1, "eps": 0.2, "g": 9.81}),
    "cybership2": ("vessel_coupled", {"m11": 25.8, "m22": 33.8, "m23": 1.0948, "m33": 2.76,
                                      "d11": 0.72, "d22": 0.89, "d23": 0.0313, "d33": 1.9}),
}
"""Set name -> (vehicle kind, parameters); Eq. (29) vessel, Eq. (30) vessel, Eq. (31) robot,
Example 2's PVTOL (m = 1, I = 0.1, eps = 0.2, g = 9.81) and the CyberShip II-like vessel."""
