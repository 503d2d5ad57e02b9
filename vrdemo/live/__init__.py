"""Live recognition: a demonstration recognised while it happens, watched, and followed by the robot.

- :mod:`.session`: one demonstration fed line by line; labels, segments and
  plan steps published as they become final; at its end the files
  ``vrdemo reason`` writes.
- :mod:`.server`, :mod:`.client`: the TCP way in (docs/live-protocol.md):
  one session a connection; a recording played to a server as a headset would.
- :mod:`.hub`, :mod:`.view`: the events to every watcher; the browser page
  (server-sent events).
- :mod:`.follow`: the simulated UR5 performing each step once the person has
  finished it.
- :mod:`.app`: ``vrdemo online``, the one orchestration of all of these.

docs/live.md is the user's page.
"""

__all__ = ["session", "server", "client", "hub", "view", "follow", "app"]
