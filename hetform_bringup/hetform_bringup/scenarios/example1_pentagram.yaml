# Example 1 of the paper (Sec. 6.1, docs/design.md#example1): eleven heterogeneous vehicles keep a
# pentagram that rotates counter-clockwise at 0.5 rad/s around a vessel leader travelling along
# the x axis at 1 m/s. Links 5->6 and 4->9 break for good at t = 5 s. Reference: docs/scenarios.md.
name: example1_pentagram
description: >-
  Paper Example 1: 11 vehicles (vessels 29 and 30, robots 31) in a pentagram rotating at
  0.5 rad/s around a vessel leader on (t, 0); links 5->6 and 4->9 break at 5 s.

vehicles:
  vessel29: {kind: vessel_diagonal, parameters: eq29}   # agents 0-3, Eq. (29)
  vessel30: {kind: vessel_diagonal, parameters: eq30}   # agents 4-6, Eq. (30)
  robot31: {kind: diff_drive, parameters: eq31}         # agents 7-10, Eq. (31)

leader:
  type: vehicle
  vehicle: vessel29
  initial_pose: [0.0, 0.0, 0.0]
  path: {type: line, speed_mps: 1.0, heading_rad: 0.0, start: [0.0, 0.0]}   # (t, 0)

# Pattern relative to the leader at t = 0; D_i(t) = R(0.5 t) P_i and d_ij = D_i - D_j.
# Inner vertex k = 1..5 at radius 3 m, angle 90 + 72 (k - 1) deg; each outer vertex at
# 9.434 m, 36 deg past an inner one (7 after 1, 8 after 2, 9 after 3, 10 after 4, 6 after 5).
pattern:
  rate_rad_s: 0.5
  vertices:
    1: {radius: 3.0, angle_deg: 90}
    2: {radius: 3.0, angle_deg: 162}
    3: {radius: 3.0, angle_deg: 234}
    4: {radius: 3.0, angle_deg: 306}
    5: {radius: 3.0, angle_deg: 378}
    7: {radius: 9.434, angle_deg: 126}
    8: {radius: 9.434, angle_deg: 198}
    9: {radius: 9.434, angle_deg: 270}
    10: {radius: 9.434, angle_deg: 342}
    6: {radius: 9.434, angle_deg: 414}

# Fig. 3(a) is missing from the text; topology of docs/design.md#example1. Offsets come from
# the pattern; weights w_61 = 0.4, w_65 = 0.6, w_93 = 0.3, w_94 = 0.7, all others 1.
agents:
  - {id: 1, vehicle: vessel29, initial_pose: [-0.045, 5.023, 0.0], neighbors: {0: 1.0}}
  - {id: 2, vehicle: vessel29, initial_pose: [-0.035, 1.616, 0.0], neighbors: {0: 1.0}}
  - {id: 3, vehicle: vessel29, initial_pose: [-1.145, -3.557, 0.0], neighbors: {0: 1.0}}
  - {id: 4, vehicle: vessel30, initial_pose: [1.071, 0.386, 0.0], neighbors: {0: 1.0}}
  - {id: 5, vehicle: vessel30, initial_pose: [3.386, -0.607, 0.0], neighbors: {0: 1.0}}
  - {id: 6, vehicle: vessel30, initial_pose: [7.314, 7.100, 0.0], neighbors: {1: 0.4, 5: 0.6}}
  - {id: 7, vehicle: robot31, initial_pose: [-7.313, 5.651, 0.0], neighbors: {1: 1.0}}
  - {id: 8, vehicle: robot31, initial_pose: [-7.481, -3.955, 0.0], neighbors: {2: 1.0}}
  - {id: 9, vehicle: robot31, initial_pose: [-0.605, -11.444, 0.0], neighbors: {3: 0.3, 4: 0.7}}
  - {id: 10, vehicle: robot31, initial_pose: [9.054, -3.967, 0.0], neighbors: {4: 1.0}}

# lambda_1 = lambda_2 = lambda_3 = -1, k1 = k2 = c = 3 for every agent (the leader too);
# phi takes its rate-aware default (0.05 at 100 Hz; the paper's 0.01 is unstable when sampled).
gains: {lambda: -1.0, k1: 3.0, k2: 3.0, c: 3.0}
bounds: {delta_x: 0.75, delta_y: 0.0, delta_omega: 0.75}

# Sec. 6's disturbances on every vehicle including the leader (the robot's plant turns
# delta_omega into its sway disturbance d * delta_omega itself).
disturbance:
  delta_x: 0.25*sin(t) + 0.5*sin(20*t)
  delta_y: 0
  delta_omega: 0.4*sin(t) + 0.5*sin(10*t)

faults:
  - {type: link_break, edge: "5->6", at_s: 5.0}
  - {type: link_break, edge: "4->9", at_s: 5.0}

timing: {duration_s: 45.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
