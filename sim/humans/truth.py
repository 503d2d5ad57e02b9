"""How the simulator's ground truth is made: from the script's phases, never from the rules.

The truth of a frame is read off the plan (:class:`~.timeline.Plan`) at the
frame's time: what the simulated person is doing in its script there. No
threshold of the rules (``epsilon_d``, ``epsilon_cos``, ``alpha``,
``contact_margin``, ...), no contact test and no connectable test is used:
those make the world's ``held``, ``contacts``, ``connectable`` and snap
events (:mod:`..physics`) and the recogniser's flags, and a truth made with
them would only measure tracking noise.

Per hand: the label of the hand's timeline segment the time falls in, which
the script writes as it plans each motion.

=========================  ==========  ==================================================
label                      phase       the script's segments
=========================  ==========  ==================================================
``Idle``                   idle        still, grip open, nothing held (start, end, after
                                       a retreat, the free hand while the other works)
``Reach``                  reaching    from the start of the move toward the part it will
                                       take until the grip closes (a hesitation stop, the
                                       wait for the button, a re-grasp's open-adjust)
``Take``                   taking      grip closed and the hand still: just after the
                                       grasp, holding a part while the other hand works,
                                       and the wait for the button with the part in place
                                       before the grip opens
``PutSomethingSomewhere``  carrying    moving while holding: lift, carry, approach, turn,
                                       push in, put down
``Release``                releasing   from the grip opening until the retreat stops
=========================  ==========  ==================================================

Two hands (``both``): written by the join script only while the bringing hand
works its part X onto the sub-assembly Y the other hand holds
(:func:`~.script.join_step`); the phase -> label table is :data:`BOTH_PHASES`.

==============  =============  ================================================
phase           label          from .. to (the script's own events)
==============  =============  ================================================
waiting         ``Idle``       the bringing hand holds X still, far from Y:
                               after each grasp of it on the table (a
                               re-grasp grasps twice), after lifting it to
                               the ready pose (lift and carry are one
                               movement, without a stop)
approaching     ``Approach``   the carry from the ready pose (17-22 cm out),
                               from when X comes within the person's aligning
                               reach of Y's connector (7-11 cm, drawn per
                               join) until X rests on Y's box, turned 26-40
                               degrees out of line (its last pose before
                               turning)
turning         ``Revolve``    the turn of X into line (to 0.3-1.7 degrees),
                               X kept on Y's box; ends when the turn ends
inserting       ``PinInHole``  from the end of the turn: the push in along the
                               connector axis and the wait for the grip
                               button, until the grip opens
(none)          null           everything else: lifting X, carrying it from the
                               ready pose while it is still out of aligning
                               reach, one hand carrying, putting down, one
                               hand working alone
==============  =============  ================================================

Where the script's boundaries and an observer's may differ, the truth keeps
the script's intent and timing:

- Approach -> Revolve: an observer with a contact tolerance sees the last
  millimetres of the approach as touching; the person is still approaching
  until it stops and starts to turn, so the truth says Approach there.
- Revolve -> PinInHole: an observer's connectable test (connectors within
  ``epsilon_d`` and ``epsilon_cos``) passes before the turn ends; the person
  is still turning, so the truth says Revolve until the pin starts to go in.
- The snap is the world's (noisy poses, the rules' thresholds); the truth's
  PinInHole ends when the script opens the grip, whether the world snapped
  or not.
"""
from __future__ import annotations

import numpy as np

from .motion import labels_at

__all__ = ["BOTH_PHASES", "truth_at"]

#: The two-hand phases of the join script and the activity each one is.
BOTH_PHASES = {"waiting": "Idle", "approaching": "Approach", "turning": "Revolve",
               "inserting": "PinInHole"}


def truth_at(plan, t: np.ndarray, hands=("left", "right")) -> list[dict]:
    """The truth of a frame at each time of ``t``: ``{"left", "right", "both"}`` from
    the plan's segments and two-hand phases (nothing else)."""
    t = np.asarray(t, float)
    labels = {h: labels_at(plan.segs[h], t) for h in hands}
    both = [None] * len(t)
    for t0, t1, phase in plan.both:
        lab = BOTH_PHASES[phase]
        i0, i1 = np.searchsorted(t, [t0, t1], side="left")
        for k in range(i0, i1):
            both[k] = lab
    return [{**{h: labels[h][k] for h in hands}, "both": both[k]} for k in range(len(t))]
