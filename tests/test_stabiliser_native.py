"""The stabiliser's tick in C++ against the Python one: the same output, tick by tick."""

import dataclasses

import numpy as np
import pytest

from sim.controller.estimator import ComEstimate
from sim.controller.ik.native import library_path
from sim.controller.references import WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig
from sim.controller.stabiliser_native import CompiledStabiliser
from sim.maths import GRAVITY_M_S2

needs_library = pytest.mark.skipif(
    library_path() is None, reason="the IK's C++ library is not built (native/ik/build.sh)"
)
DT, MASS, HEIGHT, HALF = 0.001, 90.0, 0.877, (0.1, 0.05)
WEIGHT = MASS * GRAVITY_M_S2
#: the contacts a gait goes through: double, left alone, double, right alone, in the air
CONTACTS = [(True, True), (True, False), (True, True), (False, True), (False, False)]


def walking_inputs(n_ticks: int, seed: int = 5):
    """(reference, estimate, wrenches) a tick, the same objects updated in place: the feet
    turning, the contacts cycling every 80 ticks, the loads and CoPs moving, the CoM off
    its reference by a few cm, and from time to time a loaded foot measured unloaded."""
    rng = np.random.default_rng(seed)
    reference, estimate = WalkReference(), ComEstimate()
    wrenches = np.zeros((2, 6))
    for n in range(n_ticks):
        t = n * DT
        in_contact = CONTACTS[(n // 80) % len(CONTACTS)]
        reference.in_contact[:] = in_contact
        reference.scheduled_contact[:] = CONTACTS[((n + 20) // 80) % len(CONTACTS)]
        reference.com[0] = (0.2 * t, 0.03 * np.sin(3.0 * t), HEIGHT)
        reference.com[1] = (0.2, 0.09 * np.cos(3.0 * t), 0.0)
        reference.zmp[:] = reference.com[0, :2] + rng.normal(0.0, 0.02, 2)
        for side, y in ((0, 0.1), (1, -0.1)):
            reference.sole_pose[side] = (0.2 * t + 0.05 * side, y, 0.0, 0.3 * np.sin(t + side))
        estimate.position_m[:] = reference.com[0] + rng.normal(0.0, 0.03, 3)
        estimate.velocity_m_s[:] = reference.com[1] + rng.normal(0.0, 0.1, 3)
        share = rng.uniform(0.0, 1.0)
        for side, load in ((0, share), (1, 1.0 - share)):
            fz = WEIGHT * load if in_contact[side] and rng.uniform() > 0.05 else rng.uniform(0, 40)
            dx, dy = rng.uniform(-0.15, 0.15), rng.uniform(-0.08, 0.08)
            wrenches[side] = (*rng.normal(0.0, 5.0, 2), fz, fz * dy, -fz * dx, rng.normal())
        yield reference, estimate, wrenches


def lockstep(config: StabiliserConfig, n_ticks: int = 2000) -> None:
    python = Stabiliser(config, DT, MASS, HEIGHT, HALF)
    cpp = CompiledStabiliser(config, DT, MASS, HEIGHT, HALF)
    names = ("dcm_error", "zmp_desired", "foot_tilt", "foot_height", "com_offset")
    for reference, estimate, wrenches in walking_inputs(n_ticks):
        zmp_measured = reference.zmp + 0.01
        a = python.update(reference, estimate, wrenches, zmp_measured)
        b = cpp.update(reference, estimate, wrenches, zmp_measured)
        for name in names:
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
        assert b.left_load_ratio == a.left_load_ratio
        np.testing.assert_array_equal(cpp.dcm_integral, python.dcm_integral)


@needs_library
def test_the_cpp_tick_gives_the_python_output_to_the_last_bit():
    lockstep(StabiliserConfig())


@needs_library
def test_the_cpp_tick_follows_with_other_gains_and_the_admittance():
    """Saturating gains (every clip reached), and the CoM admittance, which stays in Python."""
    config = dataclasses.replace(
        StabiliserConfig(),
        dcm_integral_gain=200.0,
        dcm_integral_max_m=0.001,
        foot_damping=0.1,
        foot_tilt_max_rad=0.02,
        force_difference_gain=1e-3,
        force_difference_max_m=0.002,
        com_admittance=5.0,
    )
    lockstep(config)


@needs_library
def test_the_cpp_tick_holds_an_edge_cop_as_the_python_one_does():
    """hold_edge_cop on, with gains that drive the desired ZMP past the soles' edges."""
    config = dataclasses.replace(StabiliserConfig(), hold_edge_cop=True, dcm_gain=40.0)
    lockstep(config)
    # the rule acted on these inputs: without it the ankles move otherwise
    held, pulled = (
        Stabiliser(dataclasses.replace(config, hold_edge_cop=on), DT, MASS, HEIGHT, HALF)
        for on in (True, False)
    )
    differ = 0
    for reference, estimate, wrenches in walking_inputs(2000):
        a = held.update(reference, estimate, wrenches).foot_tilt
        b = pulled.update(reference, estimate, wrenches).foot_tilt
        differ += not np.array_equal(a, b)
    assert differ > 100


@needs_library
def test_the_cpp_tick_disabled_gives_the_dcm_error_alone():
    lockstep(dataclasses.replace(StabiliserConfig(), enabled=False), n_ticks=200)


@needs_library
def test_the_cpp_tick_follows_a_new_reference_object():
    """Handed another reference, it reads that one's buffers (and keeps its own state)."""
    python = Stabiliser(StabiliserConfig(), DT, MASS, HEIGHT, HALF)
    cpp = CompiledStabiliser(StabiliserConfig(), DT, MASS, HEIGHT, HALF)
    inputs = walking_inputs(300)
    for n, (reference, estimate, wrenches) in enumerate(inputs):
        if n >= 150:  # a copy of every array: other buffers, the same numbers
            arrays = {
                field.name: getattr(reference, field.name).copy()
                for field in dataclasses.fields(reference)
                if isinstance(getattr(reference, field.name), np.ndarray)
            }
            reference = dataclasses.replace(reference, **arrays)
        a = python.update(reference, estimate, wrenches)
        b = cpp.update(reference, estimate, wrenches)
        np.testing.assert_array_equal(b.foot_height, a.foot_height)
        np.testing.assert_array_equal(b.foot_tilt, a.foot_tilt)
