"""The rerun recording of a run: what is logged where, and reading it back.

``sim.recording.rrd`` is the entry point (``write_recording``, ``replay``); the modules here
each log one part of a :class:`~sim.runs.results.RunResult` onto any ``rr.RecordingStream``
(a file sink, or a live viewer):

- :mod:`~sim.recording.paths`: timeline names and entity paths, shared by all.
- :mod:`~sim.recording.geometry`: sole rectangles, support polygons, quaternions (numpy).
- :mod:`~sim.recording.scene`: the 3D world (CoM, ZMP, feet, support polygon, robot).
- :mod:`~sim.recording.skeleton`: the robot's kinematic chains, from its link names.
- :mod:`~sim.world.meshes`: the robot's visual meshes per body, from the MuJoCo model.
- :mod:`~sim.recording.series`: time series of the 1 kHz trajectory and the 10 Hz solves.
- :mod:`~sim.recording.layout`: the blueprint the viewer opens on (and a live stream's).
- :mod:`~sim.recording.live`: the live stream of a run to a viewer while it goes.
- :mod:`~sim.recording.readback`: an ``.rrd`` file read back and summarised.
- :mod:`~sim.recording.outputs`: the default output folder, ``./recordings/``.
"""
