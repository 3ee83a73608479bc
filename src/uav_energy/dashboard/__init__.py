"""The terminal dashboard (Textual): live monitoring over MAVLink and log replay.

Data flows one way: a feed (:mod:`.replay_player` or :mod:`.live_feed`) runs ingest and
estimation in a worker thread and records the monitor's state into a :class:`StateBuffer`
(:mod:`.state`); the app (:mod:`.app`) samples an immutable :class:`Snapshot` of it at a
bounded rate and hands it to the panels (:mod:`.widgets`), which only display it. Nothing
here computes physics: every number on screen is the monitor's.
"""
