# expect: vehicles.robot.parameters: diff_drive: m must be positive, got -3.0
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot: {kind: diff_drive, parameters: {m: -3.0, I: 0.025, J: 6.0e-6, a: 0.33, d: 0.08, r: 0.05}}
leader:
  type: virtual
  path: {type: sine}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}]}
  - {id: 2, vehicle: robot, initial_pose: [-2.0, -1.0, 0.0], neighbors: [{id: 1, offset: [0.0, -2.0]}]}
timing: {duration_s: 5.0}
