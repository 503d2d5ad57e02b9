# The paper's example of the connector mechanism: a Phillips screw and a
# threaded hole. The screw's connector sits at its tip, forward (own z) out of
# the tip; the hole's forward points down into the plate.
name: screw
task: "screw into a threaded hole"
table: {centre: [0.0, 0.0], size: [1.2, 0.8], top: 0.75}
person_x: -0.55
meet_height: 0.35
ccc_size: 0.02
objects:
  - id: plate
    type: plate
    size: [0.12, 0.08, 0.03]
    mass: 0.3
    pos: [0.0, 0.18, 0.765]
    color: [0.45, 0.5, 0.55, 1]
    connectors:
      - {id: h0, pos: [0.035, 0, 0.003], forward: [0, 0, -1], up: [0, 1, 0], kind: thread}
  - id: screw
    type: screw
    size: [0.012, 0.012, 0.06]
    mass: 0.02
    pos: [0.05, -0.15, 0.756]
    rpy_deg: [0, 90, 0]
    color: [0.8, 0.8, 0.3, 1]
    connectors:
      - {id: tip, pos: [0, 0, 0.03], forward: [0, 0, 1], up: [0, 1, 0], kind: screw}
steps:
  - join: {bring: screw.tip, onto: plate.h0}
  - put_down: {at: [0.05, 0.05]}
