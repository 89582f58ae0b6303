"""Watching and driving a run while it goes: MuJoCo's viewer, markers, keyboard teleoperation.

``teleop`` is the keyboard's command source (testable without a display), ``markers`` draws
the plan into a MuJoCo scene, ``viewer`` is the run observer that paces the run and feeds
``window``, the process that shows it in MuJoCo's passive viewer. Only ``window`` opens a
window; ``viewer`` starts it when a run with ``--viewer`` starts.
"""
