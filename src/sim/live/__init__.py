"""Watching and driving a run while it goes: MuJoCo's viewer, markers, keyboard teleoperation.

``teleop`` is the keyboard's command source (testable without a display), ``markers`` draws
the plan into a MuJoCo scene, ``viewer`` is the run observer that shows the run in MuJoCo's
passive viewer and paces it. Only ``viewer`` needs a display, and it imports the viewer
lazily.
"""
