# Quickstart: the smallest heterogeneous formation. A virtual leader drives along the x axis at
# 1 m/s; a vessel (Eq. (29)) keeps 2 m behind and 1.5 m left of it, and a wheeled robot
# (Eq. (31)) keeps 3 m to the right of the vessel. Reference of every key: docs/scenarios.md.
#
# Both start at rest a few decimetres behind and half a metre beside their slots. On a straight
# path with constant offsets nobody's desired heading ever turns (omegabar = 0), so the paper's
# scheme alone cannot correct the lateral error (z2 needs omega != 0, Remark 3; Lemma 3 needs a
# persistently exciting omegabar; `hetform check` warns with `controller: {guidance: none}`);
# the default preset's LOS guidance closes it at the rate k_l = 0.5 1/s (docs/guidance.md).
name: quickstart
description: >-
  One virtual leader on a line, a vessel (29) and a robot (31) in a chain, constant
  offsets, no disturbances, started off their lateral lines; LOS guidance closes the gap
  (12 s run).

vehicles:
  vessel29: {kind: vessel_diagonal, parameters: eq29}
  robot31: {kind: diff_drive, parameters: eq31}

leader:
  type: virtual
  path: {type: line, speed_mps: 1.0, heading_rad: 0.0, start: [0.0, 0.0]}

agents:
  - id: 1
    vehicle: vessel29
    initial_pose: [-2.4, 1.0, 0.0]                  # slot (-2, 1.5): 0.4 m behind, 0.5 m right
    neighbors:
      - {id: 0, weight: 1.0, offset: [-2.0, 1.5]}     # d_10: 2 m behind, 1.5 m left of the leader
  - id: 2
    vehicle: robot31
    initial_pose: [-2.3, -2.6, 0.0]                 # 3 m right of the vessel's start: 0.1 m ahead, 0.6 m right
    neighbors:
      - {id: 1, weight: 1.0, offset: [0.0, -3.0]}     # d_21: 3 m right of the vessel

gains: {lambda: -1.0, k1: 3.0, k2: 3.0, c: 3.0}

timing: {duration_s: 12.0, control_rate_hz: 100.0, mode: lockstep}

record: {enabled: true}
