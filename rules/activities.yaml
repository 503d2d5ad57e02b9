# Activities of the paper: table 2 (one hand) and table 4 (two hands).
# `when` gives the attribute values that define an activity; an attribute left
# out matches any value. The definitions govern: the model labels every
# combination of attribute values as its definition says, and a combination
# no definition covers "unknown" (no activity); `vrdemo check` proves it. Users add activities in files of their own in a rules
# folder (vrdemo --rules DIR); names and patterns must be unique.
# `role` says what the activity does for a plan: action (the default), idle
# (nothing is done) or join (two sub-assemblies are joined: a snap).
# `colour` is the activity's colour in pictures.
# `min_duration` (seconds, default 0): a shorter run of the activity is a
# fragment of recognition, and joins its neighbours in a plan.
# `settle_floor` (m/s, hand movements; default: the threshold settle_floor):
# the movement's last frames, while its speed falls to rest, stay the
# movement's down to this speed (reasoner/onsets.py).
# `produces` (default none): the effects (rules/unknown.yaml, unknown.effects)
# the activity can leave on a part its hand lets go of; a release whose effect
# no activity around it produces is unknown (reasoner/unknown.py).
version: 1
# The order of reports and pictures: the paper's table 5, then the rest.
report_order: [Reach, Take, Release, Idle, Approach, Revolve, PinInHole]
activities:
  - name: Idle
    scope: hand
    min_duration: 0.3
    role: idle
    colour: "#d62728"
    when: {Moving: NotMove, ObjectInHand: "Null", ObjectActedOn: "Null", HandState: Open}
  - name: Reach
    scope: hand
    min_duration: 0.25
    colour: "#1f77b4"
    # Moving left out: a reach that slows down at its target, still empty
    # and open, is still a reach (table 2 names Move only).
    when: {ObjectInHand: "Null", ObjectActedOn: Something, HandState: Open}
  - name: Take
    scope: hand
    min_duration: 0.15
    colour: "#ff7f0e"
    aliases: [Grasp]
    # a part taken and let go again without carrying it lies where it was
    produces: [rests]
    when: {Moving: NotMove, ObjectInHand: Something, ObjectActedOn: "Null", HandState: Close}
  - name: Release
    scope: hand
    min_duration: 0.2
    colour: "#2ca02c"
    when: {Moving: Move, ObjectInHand: "Null", ObjectActedOn: "Null", HandState: Open}
  - name: PutSomethingSomewhere
    scope: hand
    min_duration: 0.25
    colour: "#17becf"
    # ObjectActedOn left out: carrying a part towards another one is still
    # putting it somewhere. A hand that holds a part still while another
    # object is acted on (NotMove, Something, Something, Close) is defined by
    # no activity: the tree calls it unknown (a user may define it: the
    # README's Hover). Where such frames only start or end a carry, slower
    # than speed_on, the onset stage gives them to it (reasoner/onsets.py).
    produces: [rests]
    when: {Moving: Move, ObjectInHand: Something, HandState: Close}
  # Two hands (table 4). Both hands hold parts of different sub-assemblies.
  # ObjectDistance far and moving (carrying the rod towards the node, still
  # far apart) is no two-hand activity: no definition covers it, so the tree
  # says no activity there, as it does for every combination no definition
  # covers ("unknown", shown as no activity). Far with contact or connectable
  # parts cannot happen (both need close) and is unknown too. The two-hand
  # labels are the trees' of the frames' attributes: a change between two
  # two-hand activities is where the flags change, as the recording gives
  # them or the rules derive them.
  - name: Idle
    scope: both
    min_duration: 0.3
    role: idle
    when: {Moving: NotMove, ObjectDistance: far, CollideFlag: "False", ConnectFlag: "False"}
  - name: Approach
    scope: both
    min_duration: 0.2
    colour: "#9467bd"
    # Moving left out: a pause while aligning the parts is still approaching.
    when: {ObjectDistance: close, CollideFlag: "False", ConnectFlag: "False"}
  - name: Revolve
    scope: both
    min_duration: 0.15
    colour: "#8c564b"
    # Moving left out: a turn pauses between strokes, the parts in contact.
    when: {ObjectDistance: close, CollideFlag: "True", ConnectFlag: "False"}
  - name: PinInHole
    scope: both
    min_duration: 0.1
    role: join
    colour: "#e377c2"
    aliases: [Pin-in-hole, Pin-in-Hole]
    produces: [joined]
    # Moving and CollideFlag left out: connectable parts that are close are
    # being joined, whether the hands pause or the boxes touch yet.
    when: {ObjectDistance: close, ConnectFlag: "True"}
