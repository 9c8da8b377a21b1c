# Quickstart: the smallest heterogeneous formation. A virtual leader drives along the x axis at
# 1 m/s; a vessel (Eq. (29)) keeps 2 m behind and 1.5 m left of it, and a wheeled robot
# (Eq. (31)) keeps 3 m to the right of the vessel. Reference of every key: docs/scenarios.md.
#
# Both start at rest a few decimetres behind their slots but exactly on their lateral lines:
# on a straight path with constant offsets nobody's desired heading ever turns (omegabar = 0),
# and then the scheme cannot correct a lateral error (z2 needs omega != 0, Remark 3; Lemma 3
# needs a persistently exciting omegabar). `hetform check` warns about exactly this. The
# along-track error decays: RMS 0.29 m at 0 s, 1 cm at 4 s, 0.2 mm at 8 s (pure closed loop).
name: quickstart
description: >-
  One virtual leader on a line, a vessel (29) and a robot (31) in a chain, constant
  offsets, no disturbances; converges within a few seconds (8 s run).

vehicles:
  vessel29: {kind: vessel_diagonal, parameters: eq29}
  robot31: {kind: diff_drive, parameters: eq31}

leader:
  type: virtual
  path: {type: line, speed_mps: 1.0, heading_rad: 0.0, start: [0.0, 0.0]}

agents:
  - id: 1
    vehicle: vessel29
    initial_pose: [-2.4, 1.5, 0.0]                  # slot (-2, 1.5): 0.4 m behind
    neighbors:
      - {id: 0, weight: 1.0, offset: [-2.0, 1.5]}     # d_10: 2 m behind, 1.5 m left of the leader
  - id: 2
    vehicle: robot31
    initial_pose: [-2.3, -1.5, 0.0]                 # slot (-2, -1.5): 0.3 m behind
    neighbors:
      - {id: 1, weight: 1.0, offset: [0.0, -3.0]}     # d_21: 3 m right of the vessel

gains: {lambda: -1.0, k1: 3.0, k2: 3.0, c: 3.0}

timing: {duration_s: 8.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
