# expect: agents[2].neighbors: agent 3 has no neighbors: it is not reachable from the leader (Assumption 2)
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot: {kind: diff_drive, parameters: eq31}
leader:
  type: virtual
  path: {type: sine}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}]}
  - {id: 2, vehicle: robot, initial_pose: [-2.0, -1.0, 0.0], neighbors: [{id: 1, offset: [0.0, -2.0]}]}
  - {id: 3, vehicle: robot, initial_pose: [-4.0, -1.0, 0.0], neighbors: []}
timing: {duration_s: 5.0}
