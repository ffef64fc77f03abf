"""Layer 6, live: the real-time servo session shared by every browser, and its bounded recording.

Pure Python + numpy (no viser): the app drives a :class:`~.session.ServoSession` through its
handle, the tests drive it directly.

May import: every layer below (core, sensors, control, sim, imaging) and :mod:`paraservo_viz.errors`.
No viser.
"""
