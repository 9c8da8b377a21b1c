# Example 2 with the paper's own leader: agent 0 is the PVTOL aircraft of Sec. 5.4
# (m = 1, I = 0.1, eps = 0.2, g = 9.81) tracking (t, sin t) with the same control law.
# EXPECTED TO STRUGGLE (docs/design.md#pvtol-leader): the PVTOL's feasible-heading ODE (7) is second
# order with an unstable equilibrium (thrust along the needed acceleration) and an undamped one
# (reversed). Started at theta = 0, as the paper says, it drifts away from its path; started at
# theta = -pi/2 it lags the path. Either way the followers form around where the leader is, not
# where the path is. example2_triangle is the same run with a virtual leader.
# Reference: docs/scenarios.md.
name: example2_pvtol_leader
description: >-
  Paper Example 2 with its PVTOL leader as a vehicle on (t, sin t); expected to struggle
  (the PVTOL's heading ODE (7) is unstable, docs/design.md#pvtol-leader).

vehicles:
  pvtol: {kind: pvtol, parameters: pvtol_example2}       # agent 0, Sec. 5.4
  robot31: {kind: diff_drive, parameters: eq31}         # agents 1-2
  vessel29: {kind: vessel_diagonal, parameters: eq29}   # agent 3
  vessel30: {kind: vessel_diagonal, parameters: eq30}   # agents 4-5

leader:
  type: vehicle
  vehicle: pvtol
  initial_pose: [0.0, 0.0, 0.0]   # at rest, heading 0 as in the paper (try -1.5708: it lags instead)
  path: {type: sine, amplitude_m: 1.0, frequency_rad_s: 1.0, speed_mps: 1.0}   # (t, sin t)

# Edges 0->1->2 and 0->4->5; agent 3 listens to 1 and 4 with w = 0.5 each. Offsets:
# d10 = d21 = d34 = (t/12 - 10, t/12 - 10), d40 = d54 = d31 = (t/12 - 10, 10 - t/12)
# (d31 follows from 3 being the midpoint of the hypotenuse 2-5).
agents:
  - id: 1
    vehicle: robot31
    initial_pose: [-9.795, -8.491, 0.0]
    neighbors:
      - {id: 0, weight: 1.0, offset: ["t/12 - 10", "t/12 - 10"]}
  - id: 2
    vehicle: robot31
    initial_pose: [-20.607, -21.477, 0.0]
    neighbors:
      - {id: 1, weight: 1.0, offset: ["t/12 - 10", "t/12 - 10"]}
  - id: 3
    vehicle: vessel29
    initial_pose: [-22.472, -0.893, 0.0]
    neighbors:
      - {id: 1, weight: 0.5, offset: ["t/12 - 10", "10 - t/12"]}
      - {id: 4, weight: 0.5, offset: ["t/12 - 10", "t/12 - 10"]}
  - id: 4
    vehicle: vessel30
    initial_pose: [-9.815, 8.831, 0.0]
    neighbors:
      - {id: 0, weight: 1.0, offset: ["t/12 - 10", "10 - t/12"]}
  - id: 5
    vehicle: vessel30
    initial_pose: [-18.791, 21.838, 0.0]
    neighbors:
      - {id: 4, weight: 1.0, offset: ["t/12 - 10", "10 - t/12"]}

gains: {lambda: -1.0, k1: 5.0, k2: 5.0, c: 5.0}
bounds: {delta_x: 0.75, delta_y: 0.0, delta_omega: 0.75}

# On every vehicle, the PVTOL leader included.
disturbance:
  delta_x: 0.25*sin(t) + 0.5*sin(20*t)
  delta_y: 0
  delta_omega: 0.4*sin(t) + 0.5*sin(10*t)

timing: {duration_s: 60.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
