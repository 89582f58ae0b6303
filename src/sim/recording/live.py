"""The live rerun stream of a full-model run: what the viewer shows while the run goes.

:class:`LiveStream` is a :class:`~sim.runs.observers.RunObserver`: every ``batch_s`` of
simulated time (20 ms by default) it sends the ticks since the last batch as whole
columns (``send_columns``), never one call per tick: the CoM/ZMP plots and the MPC
solve times. The 3D drawings go every 0.1 s (:data:`SCENE_BATCH_S`): the robot's link
frames (its meshes once, at the start), the CoM (with its ground projection and a
vertical line), the ZMP, measured and reference, and the soles. It is a simpler set than
the ``.rrd`` written after the run (:mod:`sim.recording.rrd`). When the run ends,
:func:`sim.recording.rrd.send_recording` sends the complete recording to the same
viewer, so the viewer ends with everything the ``.rrd`` has. A viewer that is slow or
gone never holds up or breaks the run: the stream stops with a warning, the outputs are
written as without it.

Only reads the world and the controller: a streamed run is the same run bit for bit.
Where it streams is a URL (:func:`grpc_url`); :func:`spawn_viewer` starts a local viewer
on 127.0.0.1 for it.
"""

import socket
import subprocess
import sys
import time

import numpy as np
import rerun as rr

from sim.errors import BadInput
from sim.recording import follow, geometry, layout, scene
from sim.recording import paths as p
from sim.recording.series import MEASURED_RGB, REFERENCE_RGB, ZMP_REF_RGB, ZMP_RGB, sim_times
from sim.runs.observers import NoObserver

#: Simulated time between two batches sent to the viewer [s].
BATCH_S = 0.02
#: The 3D drawings are sampled at the recording's scene period (every 10 ticks) ...
SCENE_PERIOD_S = scene.SCENE_PERIOD_S
#: ... and sent every this much simulated time [s]: one call per link a batch is what the
#: stream costs the loop, so the 3D view gets fewer, larger batches than the plots.
SCENE_BATCH_S = 0.1
#: The trajectory arrays streamed: measured and reference CoM and ZMP, base and soles.
STREAMED = (
    "com", "com_ref", "zmp", "zmp_ref", "base_pos", "base_quat", "left_sole", "right_sole",
)  # fmt: skip
#: How long the end of a run waits for a slow or gone viewer to take the stream [s].
FLUSH_TIMEOUT_S = 10.0
#: The address a viewer listens on when none is given (rerun's default port).
DEFAULT_PORT = 9876
LOOPBACK = "127.0.0.1"


def grpc_url(address: str) -> str:
    """The rerun gRPC URL of ``address``: a URL, ``HOST:PORT``, or a port on 127.0.0.1.

    Raises:
        BadInput: ``address`` is none of these.
    """
    address = address.strip()
    if address.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        return address
    host, _, port = address.rpartition(":")
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise BadInput(
            f"--connect {address!r}: give PORT, HOST:PORT or a rerun+http://HOST:PORT/proxy URL"
        )
    return f"rerun+http://{host or LOOPBACK}:{int(port)}/proxy"


def free_port(host: str = LOOPBACK) -> int:
    """A TCP port free on ``host`` now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def spawn_viewer(executable: str, port: int | None = None) -> str:
    """Start a rerun viewer whose gRPC server listens on 127.0.0.1; returns its URL.

    The viewer runs in its own session (it stays open after the run) on a free port, so
    it never joins a viewer someone else opened.
    """
    port = free_port() if port is None else port
    subprocess.Popen(
        [executable, "--bind", LOOPBACK, "--port", str(port), "--hide-welcome-screen"],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return f"rerun+http://{LOOPBACK}:{port}/proxy"


def wait_for_port(url: str, timeout_s: float = 10.0) -> bool:
    """Whether the server of ``url`` accepts connections within ``timeout_s``."""
    hostport = url.split("://", 1)[1].split("/", 1)[0]
    host, _, port = hostport.rpartition(":")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with socket.create_connection((host.strip("[]"), int(port)), timeout=0.5):
                return True
        except OSError:
            time.sleep(0.1)
    return False


class LiveStream(NoObserver):
    """Stream a run to a rerun viewer (or any gRPC sink) while it goes.

    Args:
        url: the viewer's gRPC URL (:func:`grpc_url`).
        name: the recording's name in the viewer.
        batch_s: simulated time between two batches [s].
        copy_to: also write the stream to this ``.rrd`` (both sinks at once); for tests
            and for keeping exactly what the viewer got.
    """

    def __init__(self, url: str, name: str = "live", batch_s: float = BATCH_S, copy_to=None):
        self.url = url
        self.name = name
        self.batch_s = batch_s
        self.copy_to = copy_to
        self.rec: rr.RecordingStream | None = None
        self._first = 0  # first tick not yet sent
        self._scene_first = 0  # first tick whose 3D drawings are not yet sent
        self._scene_batch_ticks = 1
        self._plans_sent = 0
        self._follow = follow.LowPass()
        self._links: list[tuple[int, np.ndarray]] = []  # (tick, (L, 7) poses) since the last batch
        self._bodies = np.zeros(0, dtype=int)
        self._batch_ticks = 1
        self._scene_ticks = 1
        self._period_s = 0.1
        self._batch_started = 0.0
        self._log, self._controller, self._n_logged = None, None, 0
        #: Wall time from a batch's first tick being simulated to its send returning [s].
        self.lags_s: list[float] = []
        #: Wall time spent sending each batch, the stream's cost to the loop [s].
        self.send_s: list[float] = []

    # --- RunObserver ---------------------------------------------------------------

    def started(self, physics, controller) -> None:
        """Open the stream, send the static scene (floor, meshes, styles) and the layout."""
        dt = physics.config.control_period_s
        self._batch_ticks = max(1, int(round(self.batch_s / dt)))
        self._scene_ticks = max(1, int(round(SCENE_PERIOD_S / dt)))
        self._scene_batch_ticks = max(self._batch_ticks, int(round(SCENE_BATCH_S / dt)))
        self._period_s = float(controller.config.period_s)
        self._bodies = np.arange(1, physics.model.nbody)
        names = [physics.model.body(int(i)).name for i in self._bodies]
        self._names = names
        rec = rr.RecordingStream(p.APPLICATION_ID, send_properties=True)
        sinks = [rr.GrpcSink(self.url)]
        if self.copy_to is not None:
            sinks.append(rr.FileSink(str(self.copy_to)))
        start = physics.base_position()[:2]
        rec.set_sinks(*sinks, default_blueprint=layout.live())
        self._follow = follow.LowPass()
        rec.send_recording_name(f"{self.name} (live)")
        self.rec = rec
        rec.log(p.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            p.FLOOR,
            rr.Boxes3D(
                centers=[[start[0] + 1.0, start[1], -0.005]],
                half_sizes=[[3.0, 1.5, 0.005]],
                colors=[scene.FLOOR_RGBA],
                fill_mode="solid",
            ),
            static=True,
        )
        from sim.world.meshes import body_meshes

        poses = np.zeros((1, len(names), 7))
        scene.log_link_meshes(
            rec, {"link_poses": poses, "link_names": names}, body_meshes(physics.model)
        )
        for name in names:
            rec.log(scene.link_entity(name), rr.TransformAxes3D(scene.LINK_AXIS_M), static=True)
        scene.log_point_styles(rec)
        for entity, (rgb, radius) in scene.SOLE_STYLES.items():
            rec.log(entity, rr.Points3D.from_fields(colors=[rgb], radii=[radius]), static=True)
        rec.log(p.BASE, rr.TransformAxes3D(scene.BASE_AXIS_M), static=True)
        for entity, names_ in (
            (f"{p.COM_SERIES}/x", ("com x measured [m]", "com x reference [m]")),
            (f"{p.COM_SERIES}/y", ("com y measured [m]", "com y reference [m]")),
            (f"{p.ZMP_SERIES}/x", ("zmp x measured [m]", "zmp x reference [m]")),
            (f"{p.ZMP_SERIES}/y", ("zmp y measured [m]", "zmp y reference [m]")),
        ):
            colours = (MEASURED_RGB, REFERENCE_RGB) if "com" in entity else (ZMP_RGB, ZMP_REF_RGB)
            rec.log(entity, rr.SeriesLines(names=list(names_), colors=list(colours)), static=True)
        labels = [label for _, label in p.MPC_SERIES[p.SOLVE_MS]]
        rec.log(p.SOLVE_MS, rr.SeriesPoints(names=labels), static=True)
        self._batch_started = time.perf_counter()

    def after_step(self, n, physics, controller, log) -> None:
        """Keep the link poses every scene period; send a batch every ``batch_s``.

        A viewer that goes away never stops the run: the stream stops, with one warning.
        """
        if (n + 1) % self._scene_ticks == 0:
            poses = np.empty((len(self._bodies), 7))
            poses[:, :3] = physics.data.xpos[self._bodies]
            poses[:, 3:] = physics.data.xquat[self._bodies]
            self._links.append((n, poses))
        self._log, self._controller, self._n_logged = log, controller, n + 1
        if n + 1 - self._first >= self._batch_ticks:
            scene_due = n + 1 - self._scene_first >= self._scene_batch_ticks
            self._guarded(self._send, n + 1, log, controller, scene_due)

    def finished(self, end: str) -> None:
        """Send the ticks left and how the run ended; close the stream.

        Waits at most :data:`FLUSH_TIMEOUT_S` for the viewer to take it.
        """
        rec = self.rec
        if rec is None:
            return
        if self._log is not None:
            self._guarded(self._send, self._n_logged, self._log, self._controller, True)
        self._guarded(self._close, end)

    def _close(self, end: str) -> None:
        rec, self.rec = self.rec, None
        if rec is None:
            return
        try:
            rec.log(p.RUN_END, rr.TextDocument(f"{end} (live stream)"), static=True)
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        finally:
            rec.disconnect()

    def _guarded(self, send, *args) -> None:
        """Run ``send``; on an error, warn once and stop streaming (the run goes on)."""
        if self.rec is None:
            return
        try:
            send(*args)
        except Exception as error:  # noqa: BLE001 - the viewer's trouble is not the run's
            print(f"live stream to {self.url} stopped: {error}", file=sys.stderr)
            rec, self.rec = self.rec, None
            try:
                rec.disconnect()
            except Exception:  # noqa: BLE001 - already broken
                pass

    # --- sending -------------------------------------------------------------------

    def _send(self, stop: int, log, controller, with_scene: bool = True) -> None:
        rec, first = self.rec, self._first
        if rec is None or stop <= first:
            return
        sending = time.perf_counter()
        ticks = slice(first, stop)
        sim = sim_times(log["t"][ticks])
        for a, axis in enumerate("xy"):
            for key, root in (("com", p.COM_SERIES), ("zmp", p.ZMP_SERIES)):
                values = np.column_stack([log[key][ticks, a], log[f"{key}_ref"][ticks, a]])
                rec.send_columns(
                    f"{root}/{axis}", indexes=[sim], columns=rr.Scalars.columns(scalars=values)
                )
        # the 3D drawings every scene period: the ticks whose link poses were kept
        rows = np.array([n for n, _ in self._links], dtype=int)
        if with_scene and len(rows):
            t3 = sim_times(log["t"][rows])
            ground = geometry.GROUND_LIFT_M
            scene.send_points(rec, t3, p.COM, log["com"][rows])
            scene.send_points(rec, t3, p.COM_REF, log["com_ref"][rows])
            scene.send_points(rec, t3, p.ZMP, _on_ground(log["zmp"][rows], ground))
            scene.send_points(rec, t3, p.ZMP_REF, _on_ground(log["zmp_ref"][rows], ground))
            scene.send_com_markers(rec, t3, log["com"][rows])
            for side, entity in p.SOLES.items():
                scene.send_points(rec, t3, entity, log[f"{side}_sole"][rows])
            follow.send(rec, t3, self._follow(log["t"][rows], log["base_pos"][rows]))
            rec.send_columns(
                p.BASE,
                indexes=[t3],
                columns=rr.Transform3D.columns(
                    translation=log["base_pos"][rows],
                    quaternion=geometry.xyzw(log["base_quat"][rows]),
                ),
            )
            poses = np.stack([pose for _, pose in self._links])
            for i, name in enumerate(self._names):
                rec.send_columns(
                    scene.link_entity(name),
                    indexes=[t3],
                    columns=rr.Transform3D.columns(
                        translation=poses[:, i, :3], quaternion=geometry.xyzw(poses[:, i, 3:])
                    ),
                )
        plans = controller.plans[self._plans_sent :]
        if plans:
            t_s = np.array([plan.k for plan in plans], dtype=float) * self._period_s
            values = np.array([[pl.stats.cycle_ms, pl.stats.solver_ms] for pl in plans])
            rec.send_columns(
                p.SOLVE_MS,
                indexes=[sim_times(t_s)],
                columns=rr.Scalars.columns(scalars=values),
            )
            self._plans_sent += len(plans)
        if with_scene:
            self._links.clear()
            self._scene_first = stop
        self._first = stop
        now = time.perf_counter()
        self.lags_s.append(now - self._batch_started)
        self.send_s.append(now - sending)
        self._batch_started = now

    def lag_summary(self) -> str:
        """One line: batches sent and their lag, median and worst [ms]."""
        if not self.lags_s:
            return "live: nothing streamed"
        lags, sends = np.array(self.lags_s) * 1e3, np.array(self.send_s) * 1e3
        return (
            f"live: {len(lags)} batches of {self.batch_s * 1e3:.0f} ms simulated to {self.url}; "
            f"lag {np.median(lags):.0f} ms median, {lags.max():.0f} ms worst; sending "
            f"{np.median(sends):.1f} ms median a batch ({sends.sum() / lags.sum() * 100:.1f} % "
            "of the loop)"
        )


def _on_ground(xy: np.ndarray, z: float) -> np.ndarray:
    return np.column_stack([xy[:, :2], np.full(len(xy), z)])
