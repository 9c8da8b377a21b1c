# A V of six mixed vehicles behind a virtual leader on a straight line (docs/guidance.md).
# Every follower starts at rest 1-3 m off its lateral line (and up to 1 m off along the line).
# On a straight path with constant offsets nobody's desired heading ever turns, so the paper's
# scheme (`controller: {guidance: none}`) never closes those gaps (RMS 2 m for ever); the LOS
# guidance of the default preset closes them at the rate k_l. Reference: docs/scenarios.md.
name: line_abreast
description: >-
  A V of vessels 29, 30 and robots 31 behind a virtual leader on a straight line at 1 m/s,
  started 1-3 m off their lateral lines; converges only with LOS guidance (40 s run).

vehicles:
  vessel29: {kind: vessel_diagonal, parameters: eq29}   # agents 1, 2
  vessel30: {kind: vessel_diagonal, parameters: eq30}   # agents 3, 4
  robot31: {kind: diff_drive, parameters: eq31}         # agents 5, 6

leader:
  type: virtual
  path: {type: line, speed_mps: 1.0, heading_rad: 0.0, start: [0.0, 0.0]}

# The two arms of the V are chains 0->1->3->5 (left) and 0->2->4->6 (right), each link
# 3 m back and 3 m out (the V's slots: 1 at (-3, 3), 3 at (-6, 6), 5 at (-9, 9), mirrored for
# 2, 4, 6). Initial errors against each neighbor's start, along / across the line [m]:
# 1: -0.5 / -2.0, 2: +0.5 / -1.5, 3: -0.5 / +2.5, 4: +0.5 / +1.0, 5: -0.5 / -3.0, 6: +0.5 / -1.5.
agents:
  - {id: 1, vehicle: vessel29, initial_pose: [-3.5, 1.0, 0.0], neighbors: [{id: 0, offset: [-3.0, 3.0]}]}
  - {id: 2, vehicle: vessel29, initial_pose: [-2.5, -4.5, 0.0], neighbors: [{id: 0, offset: [-3.0, -3.0]}]}
  - {id: 3, vehicle: vessel30, initial_pose: [-7.0, 6.5, 0.0], neighbors: [{id: 1, offset: [-3.0, 3.0]}]}
  - {id: 4, vehicle: vessel30, initial_pose: [-5.0, -6.5, 0.0], neighbors: [{id: 2, offset: [-3.0, -3.0]}]}
  - {id: 5, vehicle: robot31, initial_pose: [-10.5, 6.5, 0.0], neighbors: [{id: 3, offset: [-3.0, 3.0]}]}
  - {id: 6, vehicle: robot31, initial_pose: [-7.5, -11.0, 0.0], neighbors: [{id: 4, offset: [-3.0, -3.0]}]}

gains: {lambda: -1.0, k1: 3.0, k2: 3.0, c: 3.0}
bounds: {delta_x: 0.75, delta_y: 0.0, delta_omega: 0.75}

# Sec. 6's disturbances on every vehicle.
disturbance:
  delta_x: 0.25*sin(t) + 0.5*sin(20*t)
  delta_y: 0
  delta_omega: 0.4*sin(t) + 0.5*sin(10*t)

timing: {duration_s: 40.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
