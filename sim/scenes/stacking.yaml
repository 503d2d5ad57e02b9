# Blocks on a table, stacked into a tower (no connectors: nothing snaps).
#
# The `stack` step: `stack: {blocks: [ids...], height: N}` builds a tower of N
# of the listed blocks (N defaults to all of them). The person draws the
# tower's order from their seeded rng (a random choice of N blocks, in a
# random order), so it varies with the seed and the person. The first block
# drawn is the tower's base and stays where it lies; the dominant hand takes
# each next block from the table, carries it above the tower (aligned with the
# block below, turned to it modulo 90 degrees), lowers it onto it and lets go
# a few mm above, so it comes to rest on it; the other hand stays idle.
# Truth: the lowering and the wait for the grip button are `Stack` on the
# dominant hand's channel (sim/humans/script.py, sim/humans/truth.py).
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
steps:
  - stack: {blocks: [block_1, block_2, block_3, block_4], height: 3}
