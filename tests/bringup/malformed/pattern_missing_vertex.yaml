# expect: agents[1].neighbors.1.offset: no offset given and pattern.vertices has no vertex for agent 2
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot: {kind: diff_drive, parameters: eq31}
leader:
  type: virtual
  path: {type: sine}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}]}
  - {id: 2, vehicle: robot, initial_pose: [-2.0, -1.0, 0.0], neighbors: {1: 1.0}}
timing: {duration_s: 5.0}
pattern:
  rate_rad_s: 0.5
  vertices: {1: [0.0, 3.0]}
