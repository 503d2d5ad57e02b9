# Activities of the paper: table 2 (one hand) and table 4 (two hands).
# `when` gives the attribute values that define an activity; an attribute left
# out matches any value. Users add activities in files of their own in a rules
# folder (vrdemo --rules DIR); names and patterns must be unique.
version: 1
activities:
  - name: Idle
    scope: hand
    when: {Moving: NotMove, ObjectInHand: "Null", ObjectActedOn: "Null", HandState: Open}
  - name: Reach
    scope: hand
    when: {Moving: Move, ObjectInHand: "Null", ObjectActedOn: Something, HandState: Open}
  - name: Take
    scope: hand
    aliases: [Grasp]
    when: {Moving: NotMove, ObjectInHand: Something, ObjectActedOn: "Null", HandState: Close}
  - name: Release
    scope: hand
    when: {Moving: Move, ObjectInHand: "Null", ObjectActedOn: "Null", HandState: Open}
  - name: PutSomethingSomewhere
    scope: hand
    when: {Moving: Move, ObjectInHand: Something, ObjectActedOn: "Null", HandState: Close}
  - name: Idle
    scope: both
    when: {Moving: NotMove, ObjectDistance: far, CollideFlag: "False", ConnectFlag: "False"}
  - name: Approach
    scope: both
    when: {Moving: Move, ObjectDistance: close, CollideFlag: "False", ConnectFlag: "False"}
  - name: Revolve
    scope: both
    when: {Moving: Move, ObjectDistance: close, CollideFlag: "True", ConnectFlag: "False"}
  - name: PinInHole
    scope: both
    aliases: [Pin-in-hole, Pin-in-Hole]
    when: {Moving: Move, ObjectDistance: close, CollideFlag: "True", ConnectFlag: "True"}
