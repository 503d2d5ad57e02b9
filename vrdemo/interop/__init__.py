"""The tools a lab already has: ROS bags in, Rerun and Foxglove (MCAP) files out.

- :mod:`.rig`: the map file of ``vrdemo import`` (which tf frames and topics
  are the hands, the parts and the grips), read and validated.
- :mod:`.bags`: ROS 1 and ROS 2 bags (sqlite3 or MCAP storage) read with
  rosbags, no ROS installed, and resampled into a recording (format v1).
- :mod:`.export`: a recording, its labels, segments and plan as a Rerun
  recording (``.rrd``) or an MCAP file with Foxglove's schemas.

No PyBullet here (pyproject's import contracts say so). docs/interop.md is
the user's page.
"""

__all__ = ["rig", "bags", "export"]
