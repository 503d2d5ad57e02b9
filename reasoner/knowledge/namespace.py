"""The vrdemo ontology's IRIs, declared once.

``VR`` is a closed namespace: a mistyped term raises ``AttributeError`` at
once instead of minting a new IRI.

>>> str(VR.Frame)
'https://w3id.org/vrdemo/ontology#Frame'
>>> VR.Fraem
Traceback (most recent call last):
...
AttributeError: term 'Fraem' not in namespace 'https://w3id.org/vrdemo/ontology#'
"""
from __future__ import annotations

from rdflib import URIRef
from rdflib.namespace import DefinedNamespace, Namespace

__all__ = ["VR", "SOMA", "DUL", "ONTOLOGY_IRI", "VERSION_IRI", "BASE", "DATA",
           "ACTIVITIES_IRI", "TREE_RULES_IRI", "SWRL_VAR"]

ONTOLOGY_IRI = "https://w3id.org/vrdemo/ontology"
VERSION_IRI = "https://w3id.org/vrdemo/ontology/0.1.0"
BASE = ONTOLOGY_IRI + "#"
#: The generated activity definitions (``ontology/activities.owl``); same ``#`` terms as ``VR``.
ACTIVITIES_IRI = ONTOLOGY_IRI + "/activities"
#: An ontology holding a learnt tree's SWRL rules (built in memory).
TREE_RULES_IRI = ONTOLOGY_IRI + "/tree-rules"
#: SWRL variables, spelt as owlready2 writes them.
SWRL_VAR = Namespace("urn:swrl#")
#: Where generated individuals (frames, segments, steps of one recording) live.
DATA = Namespace("https://w3id.org/vrdemo/data/")


class VR(DefinedNamespace):
    """Terms of the core ontology (``ontology/vrdemo.ttl``)."""
    _NS = Namespace(BASE)
    _fail = True
    _underscore_num = True
    _extras = [
        # attribute values are individuals named <Attribute>_<value>
        "Moving_Move", "Moving_NotMove", "ObjectInHand_Something", "ObjectInHand_Null",
        "ObjectActedOn_Something", "ObjectActedOn_Null", "HandState_Open", "HandState_Close",
        "ObjectDistance_far", "ObjectDistance_close", "CollideFlag_True", "CollideFlag_False",
        "ConnectFlag_True", "ConnectFlag_False",
    ]

    # classes: what was observed
    Recording: URIRef
    Frame: URIRef
    Hand: URIRef
    HandFrame: URIRef          # one hand in one frame (carries the one-hand attributes)
    PhysicalObject: URIRef
    Connector: URIRef
    AttributeValue: URIRef
    # the value classes, one per attribute
    MovingValue: URIRef
    ObjectInHandValue: URIRef
    ObjectActedOnValue: URIRef
    HandStateValue: URIRef
    ObjectDistanceValue: URIRef
    CollideFlagValue: URIRef
    ConnectFlagValue: URIRef
    # classes: activities
    Activity: URIRef
    OneHandActivity: URIRef
    TwoHandActivity: URIRef
    GranularActivity: URIRef   # table 2's Granular: Approach, Revolve, PinInHole (section 3.5)
    Idle: URIRef
    Reach: URIRef
    Take: URIRef
    Release: URIRef
    PutSomethingSomewhere: URIRef
    TwoHandIdle: URIRef
    Approach: URIRef
    Revolve: URIRef
    PinInHole: URIRef
    # classes: segments and tasks
    Segment: URIRef
    TaskGraph: URIRef
    TaskStep: URIRef
    Effect: URIRef
    Snap: URIRef               # an event (dul:Event) that causes a SOMA:LinkageState state
    Resting: URIRef            # a hand (or both) at rest: a SOMA:PhysicalState, observed by Idle frames
    # hands as individuals (a recording's hands may also be minted in DATA)
    LeftHand: URIRef
    RightHand: URIRef

    # object properties
    inRecording: URIRef
    hand: URIRef               # HandFrame/Segment -> Hand
    ofFrame: URIRef            # HandFrame -> Frame
    handFrame: URIRef          # Frame -> HandFrame
    hasConnector: URIRef       # PhysicalObject -> Connector
    moving: URIRef             # -> MovingValue
    objectInHand: URIRef       # -> ObjectInHandValue (Something/Null)
    objectActedOn: URIRef      # -> ObjectActedOnValue
    handState: URIRef          # -> HandStateValue
    objectDistance: URIRef     # Frame -> ObjectDistanceValue
    collideFlag: URIRef
    connectFlag: URIRef
    holds: URIRef              # HandFrame/Segment -> PhysicalObject (which object)
    actsOn: URIRef             # HandFrame/Segment -> PhysicalObject
    activity: URIRef           # Segment/TaskStep/HandFrame/Frame -> Activity class (punned) or individual
    involves: URIRef           # Segment/TaskStep -> PhysicalObject
    observes: URIRef           # HandFrame/Frame -> dul:Event it observes (under dul:isAbout)
    segment: URIRef            # TaskStep -> Segment
    step: URIRef               # TaskGraph -> TaskStep
    next: URIRef               # TaskStep -> TaskStep (immediate order)
    dependsOn: URIRef          # TaskStep -> TaskStep (must happen before)
    effect: URIRef             # TaskStep -> Effect
    joins: URIRef              # Snap -> Connector (two)
    precedes: URIRef           # TaskStep -> TaskStep, transitive (next is a sub-property)
    hasAttributeValue: URIRef  # super-property of the seven attribute properties
    Provenance: URIRef         # Given, Derived
    Given: URIRef
    Derived: URIRef
    objectInHandSource: URIRef  # HandFrame -> Provenance
    collideFlagSource: URIRef  # Frame -> Provenance
    connectFlagSource: URIRef  # Frame -> Provenance
    RecognitionStage: URIRef   # OnsetStage
    OnsetStage: URIRef
    refinedBy: URIRef          # HandFrame -> RecognitionStage
    refinedActivity: URIRef    # HandFrame/Frame -> the activity class a stage gave it (punned)
    # datatype properties
    derived: URIRef            # Snap -> boolean: from the connector mechanism (no snap events)
    time: URIRef               # Frame -> xsd:double seconds
    index: URIRef              # Frame/TaskStep -> xsd:integer
    line: URIRef               # Frame -> xsd:integer (line in the recording)
    speed: URIRef              # HandFrame -> xsd:double m/s
    angularSpeed: URIRef       # HandFrame -> xsd:double rad/s
    distance: URIRef           # Frame -> xsd:double m
    startTime: URIRef
    endTime: URIRef
    startFrame: URIRef
    endFrame: URIRef
    duration: URIRef
    channel: URIRef            # "left", "right", "both"
    objectType: URIRef
    label: URIRef              # the activity's name as a literal (for queries)
    demonstrations: URIRef     # TaskGraph/TaskStep -> xsd:integer (how many demonstrations agree)
    # plans: goals of the steps
    Goal: URIRef
    Pose: URIRef
    goal: URIRef               # TaskStep -> Goal
    role: URIRef               # TaskStep -> "action" | "join"
    goalType: URIRef           # Goal -> reach, take, move, place, align, join, release
    goalObject: URIRef         # Goal -> PhysicalObject
    referenceObject: URIRef    # Goal -> PhysicalObject (whose frame the pose is in)
    assemblyPart: URIRef       # Goal -> PhysicalObject (a part of the carried sub-assembly)
    movedConnector: URIRef     # Goal -> Connector
    referenceConnector: URIRef
    grasp: URIRef              # Goal -> Pose (the hand in the part's frame)
    pose: URIRef               # Goal -> Pose
    posX: URIRef               # Pose -> xsd:double metres
    posY: URIRef
    posZ: URIRef
    quatX: URIRef              # Pose -> xsd:double, unit quaternion x y z w
    quatY: URIRef
    quatZ: URIRef
    quatW: URIRef
    positionSpread: URIRef     # Pose -> xsd:double m (merged plans)
    angleSpread: URIRef        # Pose -> xsd:double degrees
    samples: URIRef            # Pose -> xsd:integer
    unattachedEffect: URIRef   # TaskGraph -> Effect no step achieves


#: SOMA, the activity ontology behind KnowRob: IRIs declared locally, never fetched.
SOMA = Namespace("http://www.ease-crc.org/ont/SOMA.owl#")
#: DOLCE+DnS Ultralite, SOMA's upper ontology (SOMA's copy keeps this term namespace): declared locally.
DUL = Namespace("http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#")
