# What makes a segment unknown: what no known activity explains (reasoner/unknown.py,
# docs/unknown.md). The first half of learning new activities on demand: a
# segment must be noticed before it can be learnt. Nothing here names a new
# activity; the criteria only say what the known ones do not explain. A user's
# rules folder may repeat this section: a key given again overrides, not_new
# entries add to these, an effects list replaces this one.
version: 1
unknown:
  patterns:
    # 1. An attribute pattern no definition covers: a run of frames whose
    # combination of attribute values (per hand, or for both hands) no
    # activity's `when` covers, which the model labels no activity (it has
    # learnt no activity there), and which none of not_new explains.
    # s: a shorter run is a fragment of recognition, not an activity: the
    # onset stage may move a movement's edge by up to onset_max_back (0.40 s)
    # from where the trees put it, so a run of no activity this short lies
    # where an edge could be. On the shipped examples the longest such run is
    # 0.27 s (a hand holding a part still, aiming it at its mate, between a
    # carry and the two-hand approach).
    min_duration: 0.40
    # Combinations left undefined on purpose (rules/activities.yaml says why):
    # their runs are no activity, not a new one.
    not_new:
      - scope: both
        when: {Moving: Move, ObjectDistance: far, CollideFlag: "False", ConnectFlag: "False"}
        why: >-
          both hands hold parts and carry them, still far apart: each hand's
          own activity (PutSomethingSomewhere, Take) says what is done, and
          table 4 defines no two-hand activity for it
  release:
    # 2. An effect no known activity produces, read where a hand lets go of a
    # part (the part leaves the hand: ObjectInHand changes from it).
    # s after the release at which the part's pose is read: long enough for a
    # part let go a few millimetres above its rest to settle (free fall of
    # 5 mm takes 0.03 s; a simulated part settles within 0.1 s), short enough
    # that the next grasp has not moved it (the fastest reach-and-take of the
    # examples takes over 0.5 s). The recording's last frame when it ends sooner.
    settle: 0.25
    # s either side of the release in which a snap (given or derived) naming
    # the part joins it: a derived snap is at the release frame itself, an
    # application's snap event may come a few frames later.
    snap_window: 0.10
  # The effects a release can have, in precedence order: the first that holds
  # is the release's effect. Activities declare the effects they produce
  # (rules/activities.yaml, produces:); an activity that lets no part go
  # produces none. A release whose effect none of the activities around it
  # (the releasing hand's segment that ends there, and the two-hand segments
  # of the hold with that part) produce is unknown, with the effect named.
  effects:
    - name: joined
      holds: snap
      description: the part is joined to another sub-assembly (a snap names it)
    - name: on_top_of
      holds: relation
      relation: on_top_of
      description: the part rests on top of another part (on_top_of(part, other))
    - name: rests
      holds: otherwise
      description: the part lies where it was let go (on the table, or as it was)
  relations:
    # on_top_of(a, b): a rests on b. Read from the parts' boxes (the header's
    # `size`, in each part's frame) at their poses.
    on_top_of:
      # m: a's lowest point minus b's highest point. A resting part's box
      # touches the other's: 0 up to the trackers' noise (0.6 to 1.5 mm a
      # frame) and a collider's skin (contact_margin, 5 mm). So from 5 mm into
      # b (colliders overlap) to 10 mm above it (a skin of 5 mm plus the
      # noise, with room to spare); more than 10 mm is a gap, not resting.
      gap_min: -0.005
      gap_max: 0.010
      # m: a's centre, seen from b's frame, lies over b's upward face, this far
      # inside its edges at least. 0: anywhere over the face, so a block set
      # down askew but still on its support counts, and a part beside b (its
      # centre past b's edge, resting on the table) does not.
      inset: 0.0
      # rad: b's upward face is within this of horizontal (20 degrees); a part
      # leaning on a tilted one rests against it, not on top of it.
      max_tilt: 0.35
      # The relation's approach: the act that makes it. An unexplained
      # on_top_of effect is reported over the frames of the same hold, up to
      # the release, in which the part let go was already being set on the
      # other: over its upward face (the tilt above) and coming down onto it.
      # Ratio: a's lowest point from gap_min up to this many of a's own
      # heights above b's top. A person setting something down brings it over
      # its support with room to see and steer it, its bottom clear of the
      # support's top by less than its own size, then lowers it the last
      # stretch straight down; higher up it is still being carried.
      approach_height: 1.0
      # m: and a's centre, seen from b's frame, this far inside the edges of
      # b's upward face at least: aligned over it, as a part is before it is
      # lowered onto a support (a part still sliding in sideways at hover
      # height is carried, not yet set down).
      approach_inset: 0.015
