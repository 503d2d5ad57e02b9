# Blocks on a table, for a later "stack" activity: no connectors, no task
# steps yet (the demonstrator has no stacking script).
name: stacking
task: "stack the blocks"
table: {centre: [0.0, 0.0], size: [1.2, 0.8], top: 0.75}
person_x: -0.55
types:
  block: {size: [0.05, 0.05, 0.05], mass: 0.1}
objects:
  - {id: block_1, type: block, pos: [0.00, -0.15, 0.775], color: [0.8, 0.2, 0.2, 1]}
  - {id: block_2, type: block, pos: [0.10, -0.05, 0.775], color: [0.2, 0.7, 0.2, 1]}
  - {id: block_3, type: block, pos: [0.05, 0.10, 0.775], color: [0.2, 0.3, 0.8, 1]}
  - {id: block_4, type: block, pos: [0.15, 0.20, 0.775], rpy_deg: [0, 0, 30], color: [0.9, 0.8, 0.2, 1]}
steps: []
