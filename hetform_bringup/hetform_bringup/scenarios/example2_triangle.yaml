# Example 2 of the paper (Sec. 6.2, docs/design.md#example2): six vehicles keep an isosceles right
# triangle that shrinks with time (legs sqrt(2) (20 - t/6)) behind a leader on the sine path
# (t, sin t). The leader is virtual here (docs/design.md#pvtol-leader: a PVTOL vehicle leader drifts
# from or lags its path); example2_pvtol_leader is the variant with the paper's PVTOL.
# Reference: docs/scenarios.md.
name: example2_triangle
description: >-
  Paper Example 2: robots 31, vessels 29 and 30 in a shrinking triangle behind a virtual
  leader on (t, sin t).

vehicles:
  robot31: {kind: diff_drive, parameters: eq31}         # agents 1-2
  vessel29: {kind: vessel_diagonal, parameters: eq29}   # agent 3
  vessel30: {kind: vessel_diagonal, parameters: eq30}   # agents 4-5

leader:
  type: virtual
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

disturbance:
  delta_x: 0.25*sin(t) + 0.5*sin(20*t)
  delta_y: 0
  delta_omega: 0.4*sin(t) + 0.5*sin(10*t)

timing: {duration_s: 60.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
