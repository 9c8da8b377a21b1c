# expect: gains.lambda: lambda = 1 must be negative (Eq. (8), Lemma 1); affects agents 1-2
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot: {kind: diff_drive, parameters: eq31}
leader:
  type: virtual
  path: {type: sine}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}]}
  - {id: 2, vehicle: robot, initial_pose: [-2.0, -1.0, 0.0], neighbors: [{id: 1, offset: [0.0, -2.0]}]}
timing: {duration_s: 5.0}
gains: {lambda: 1.0}
