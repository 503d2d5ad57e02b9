"""The robot: a simulated UR5 with a two-finger gripper that performs a demonstrated task.

``ur5`` (the published kinematics and a URDF built from it), ``ik`` (closed-form
inverse kinematics), ``trajectory`` (time-scaled joint and straight-line
motions), ``perception`` (a part's pose from depth and segmentation
pixels), ``planner`` (plan steps to primitive calls) and ``check`` (the end
state against the demonstration's) are pure; ``arm`` (moving the arm), ``camera``
(rendering), ``world`` (the scene with the robot and the connector mechanism),
``primitives``, ``executor`` and ``trees`` (performing a plan, the last as a
py_trees behaviour tree) are the PyBullet shells.
"""
