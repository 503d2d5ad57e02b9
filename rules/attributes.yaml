# Attributes of paper tables 1 and 3 and how the reasoner computes them.
# Thresholds are in SI units (metres, seconds, radians). Every threshold named
# here must be given; a user's rules folder may override any of them by
# repeating this file's `thresholds` section with other values.
version: 1
thresholds:
  # Moving (table 1: hand speed above c). Speeds are measured over a sliding
  # window in time (not frames, so uneven frame times do not matter) and the
  # state switches with hysteresis, so tracking jitter does not flicker it.
  speed_window: 0.30      # s, centred window over which linear and angular speed are measured
  speed_on: 0.04          # c, m/s: a still hand starts Moving above this
  speed_off: 0.02         # m/s: a moving hand stops below this (and below angular_off)
  angular_on: 0.60        # rad/s: a hand turning in place (revolving a part) is Moving
  angular_off: 0.30       # rad/s
  # Where a movement begins and ends (reasoner/onsets.py): Moving's window of
  # 0.3 s is long enough that tremor and tracking noise never make a still hand
  # move, but a centred window spreads a movement's start and end over half
  # its length (13 frames) either way. The edges are placed with the hand's
  # speeds over a short window instead: a movement begins where the hand sets
  # off (its speed over onset_window above onset_floor, or its angular speed
  # above angular_off) and ends where it comes to rest (below settle_floor).
  # Chosen on synthetic movements of known start and end (benchmarks/accuracy.py
  # edges: six speed profiles, 5 to 40 cm, 0.4 to 1.4 s, three levels of noise)
  # and the simulated people's tuning styles (docs/accuracy.md): the labels'
  # edges lie within 1 to 3 frames of the true ones at the median, for minimum-
  # jerk, sine, trapezoid and brisk movements alike. 15 mm/s is the 99th
  # percentile of a still hand's speed over the short window with 0.6 mm of
  # tracking noise a frame (a typical simulated person), and its median with
  # 1.5 mm (the noisiest): a noisier hand's edges may reach further out, never
  # more than onset_max_back.
  onset_window: 0.14      # s, centred window of the speeds that place a movement's edges
  onset_floor: 0.015      # m/s: over onset_window, above this the hand has set off
  onset_max_back: 0.40    # s: how far an edge may move from where the trees put it
  settle_floor: 0.015     # m/s: ... and below this it has come to rest (a movement's definition may give its own)
  # ObjectActedOn (table 1: the object the hand approaches, distance -> 0).
  acted_on_radius: 1.00   # m from the hand to the object's box: a reach can start an arm's length away
  approach_speed: 0.02    # m/s the distance must shrink by for the hand to be approaching
  # cosine: the hand heads for the object's centre (within 60 degrees), not past it; and
  # ObjectDistance's pair lies within 60 degrees of its own axis, not beside it
  approach_heading: 0.50
  acted_on_hold: 0.30     # m: a hand that has approached an object and stays this close keeps acting on it
  # m/s: ... unless it moves away from it faster than this; and two held parts whose
  # connectors move apart faster than this are not being brought together (ObjectDistance)
  recede_speed: 0.05
  # ObjectInHand when a recording has no `held` field (spec): the nearest
  # object within this distance of the hand, when the grip closes.
  grasp_radius: 0.10      # m from the hand (its tracked point) to the object's box
  # ObjectDistance (table 3): close when the held objects are nearer than alpha.
  alpha: 0.10             # m, between the nearest connectors (object centres when there are none)
  # ... of the connector pairs that face each other: d_forward (equation 2's
  # first term) below this. 1.0 is forward axes less than 90 degrees apart. A
  # rod lifted beside a node swings its far end past the node's free holes,
  # pointing across or away from them: near, but not coming together. Nor is a
  # pair that passes beside its mate (its offset more than acos(approach_heading)
  # off the pair's axis, unless within epsilon_d) or moves away from it (faster
  # than recede_speed, from the hands' velocities).
  facing_cos: 1.0
  # Connect-flag (equations 1 and 2), when a recording has no `connectable` field.
  # The shipped parts' holes are 12 mm deep (a node's and the plate's connector
  # sits 12 mm inside its box), so a pin that only rests on the mate, or is
  # being turned into line on it, keeps its connector at least 12 mm from the
  # hole's; 13 mm is the pin entering the hole. Parts with other depths need
  # their own value.
  epsilon_d: 0.013        # m between connector centres
  # 0.03 is the pin within about 10 degrees of the hole's axis (14 about one
  # axis alone). A pin turned 20 degrees off still rests on the mate's face, at
  # its hole's mouth: with 0.10 the last 20 degrees of every turn into line
  # were connectable. Chosen on the shipped examples (docs/accuracy.md).
  epsilon_cos: 0.03       # d_forward + d_up
  # A derived Connect-flag, once on, stays on while the pair is within these looser
  # bounds (hysteresis): tracking noise at the threshold does not flicker it, and a pin
  # pushed on past a connector that marks the hole's mouth (another application's
  # parts may put it there) is still connectable. 0.025 m is epsilon_d plus the
  # shipped holes' 12 mm depth; 0.06 twice epsilon_cos.
  epsilon_d_keep: 0.025
  epsilon_cos_keep: 0.06
  # Collide-flag when a recording has no `contacts` field: boxes overlap or
  # are nearer than this.
  contact_margin: 0.005   # m
  # A derived Collide-flag, once on, stays on while the boxes are nearer than this
  # (hysteresis): a part turned on its mate with the hand's tremor does not flicker it.
  contact_keep: 0.008     # m
attributes:
  - name: Moving
    scope: [hand, both]
    values: [Move, NotMove]
    computed: >-
      Move when the hand's smoothed linear speed exceeds speed_on or its
      angular speed exceeds angular_on; back to NotMove when both fall below
      speed_off and angular_off. For two hands: Move when either hand moves.
  - name: ObjectInHand
    scope: [hand]
    values: [Something, Null]
    computed: the object the hand holds (`held`, or derived with grasp_radius)
  - name: ObjectActedOn
    scope: [hand]
    values: [Something, Null]
    computed: >-
      the nearest object within acted_on_radius that the hand approaches
      faster than approach_speed and heads for (its velocity within
      acos(approach_heading) of the way to the object's centre), kept while the empty hand stays within
      acted_on_hold of it and does not move away faster than recede_speed;
      never the object in the hand
  - name: HandState
    scope: [hand]
    values: [Open, Close]
    computed: the controller's grip button
  - name: ObjectDistance
    scope: [both]
    values: [far, close]
    computed: >-
      the distance between the two held objects' nearest connectors that face
      each other (d_forward below facing_cos) is below alpha; far when no pair
      faces; the objects' centres when an assembly has no connectors
  - name: CollideFlag
    scope: [both]
    values: ["True", "False"]
    computed: the two held objects (or their sub-assemblies) touch
  - name: ConnectFlag
    scope: [both]
    values: ["True", "False"]
    computed: a connector pair of the two held objects meets equations 1 and 2
