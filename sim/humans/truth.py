"""How the simulator's ground truth is made: the script's phases, and the world's state.

The truth of a frame is read off the plan (:class:`~.timeline.Plan`) at the
frame's time: what the simulated person is doing in its script there
(:func:`truth_at`). The plan knows no threshold of the rules. Which two-hand
activity a join is in, though, is what table 4 of the paper defines it to
be over the true state of the world (:func:`two_hand_truth`): a pair whose
connectors the world finds connectable is in PinInHole, a pair that touches
in Revolve, and a pair brought together without either in Approach. The
world (:mod:`..physics`) applies it, frame by frame, with the contacts and
connectable pairs it writes into the recording, so the truth of a recording
never contradicts the flags it gives.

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
                                       push in, put down; in a stack step the lift and
                                       the carry to the hover pose above the lower block
``Stack``                  stacking    a stack step (:func:`~.script.stack_step`) only:
                                       from the start of the straight lowering of the
                                       carried block from its hover pose above the block
                                       below (its bottom 0.45-0.7 of its height plus the
                                       let-go gap above that block's top, aligned with
                                       it) until the grip opens (the frames up to, not
                                       including, the first frame with the grip open),
                                       the wait for the button with the block a few mm
                                       above the lower one included
``Release``                releasing   from the grip opening until the retreat stops
=========================  ==========  ==================================================

``Stack`` is the simulator's own label: the shipped rules define no such
activity (a recording carries it as any other truth label; the reader does
not check labels against the rules).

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

The phases say when a join's two hands work together (from when X comes
within aligning reach of Y until the grip opens); within them, and wherever
both hands hold parts of different sub-assemblies, the world's state says
which activity it is:

- the world finds a connector pair of the two held sub-assemblies
  connectable (equations 1 and 2 with the world's own thresholds, the VR
  engine's): PinInHole, whatever the script's phase (a turn that ends in line
  is connectable before the push starts);
- they touch (the world's contacts): Revolve;
- neither, within the join's phases: Approach (a turn made with a gap
  between the parts is no Revolve).

The hand channels stay the script's: a movement's label begins in the frame
the hand begins to move and ends in the frame it stops.
"""
from __future__ import annotations

import numpy as np

from .motion import labels_at

__all__ = ["BOTH_PHASES", "JOIN_PHASES", "truth_at", "two_hand_truth"]

#: The two-hand phases of the join script and the activity each one is.
BOTH_PHASES = {"waiting": "Idle", "approaching": "Approach", "turning": "Revolve",
               "inserting": "PinInHole"}
#: The labels of a join's phases while the two hands work together (not the wait before).
JOIN_PHASES = frozenset(BOTH_PHASES[p] for p in ("approaching", "turning", "inserting"))


def two_hand_truth(phase: str | None, touching: bool, connectable: bool) -> str | None:
    """The two-hand activity of a frame whose hands hold parts of different sub-assemblies.

    ``phase`` is the script's label there (:func:`truth_at`), ``touching``
    and ``connectable`` the world's state of the two held sub-assemblies.
    Table 4 decides: connectable is PinInHole, touching Revolve, and within a
    join's phases (:data:`JOIN_PHASES`) neither is Approach; elsewhere the
    script's label stands (a wait far apart is Idle, a carry no activity).

    >>> two_hand_truth("Revolve", touching=False, connectable=False)
    'Approach'
    >>> two_hand_truth("Approach", touching=False, connectable=True)
    'PinInHole'
    >>> two_hand_truth(None, touching=False, connectable=False) is None
    True
    """
    if connectable:
        return "PinInHole"
    if touching:
        return "Revolve"
    if phase in JOIN_PHASES:
        return "Approach"
    return phase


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
