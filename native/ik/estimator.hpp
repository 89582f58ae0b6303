// The estimator's tick in C++: src/sim/controller/estimator.py's ComEstimator.update, with
// the same Pinocchio calls and the same scalar maths in the same order, so the estimate is
// the Python one to the last bit (tests/test_estimator_native.py).
//
// Leg odometry on the measured q (base at the origin, the IMU's orientation, the encoders'
// joints): forward kinematics, both soles' placements and the CoM; the anchor foot (the
// more loaded one, changed when the other takes 1.2 times its load); each sole's pose and
// tilt (R = Rz(yaw) Ry(pitch) Rx(roll)); the ZMP of the F/T wrenches; the CoM's
// finite-difference velocity low-passed, and the LIPM Kalman filter's step. Every array is
// the caller's (NumPy, C order). Included by ik_tick.cpp: one translation unit, one build
// of Pinocchio's headers.

#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "pinocchio/algorithm/center-of-mass.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/multibody.hpp"

namespace sim_estimator
{
// The scalars of the estimator the tick uses, in this order.
enum ConfigIndex
{
  kDt,
  kAlpha,        // the low-pass's 1 - exp(-2 pi f dt)
  kZmpMinForce,  // EstimatorConfig.zmp_min_force_n
  kKalman,       // 1: velocity = "lipm_kalman", 0: "low_pass"
  kA11, kA12, kA21, kA22,  // the LIPM filter's transition over a tick
  kB1, kB2,                // ... times the ZMP
  kK1, kK2,                // its steady-state gain
  kConfigSize,
};

// The caller's buffers, in this order (all float64, C order).
enum BufferIndex
{
  kQ,              // the full q (nq), base position 0, orientation and joints written
  kWrenches,       // this tick's wrenches (2, 6), world frame, about the sole origins
  kState,          // anchor side, anchor's world position (3), started (0 or 1)
  kOdometryCom,    // the unfiltered odometry CoM (3)
  kCom,            // the CoM estimate (3)
  kComVelocity,    // its velocity (3)
  kZmp,            // the measured ZMP (2), NaN below the force
  kSoles,          // each sole's x, y, z, yaw (2, 4)
  kSoleTilts,      // each sole's roll, pitch (2, 2)
  kLipmPosition,   // the filter's state: c (2) ...
  kLipmVelocity,   // ... and its velocity (2)
  kKinematics,     // the kinematics of q (kKinematicsSize), base at the origin
  kBufferCount,
};

// Where the kinematics of q sit in kKinematics.
enum KinematicsOffset : int
{
  kLeftSole = 0,    // left sole frame origin x, y, z
  kRightSole = 3,   // right sole frame origin
  kLeftAngles = 6,  // left sole yaw, roll, pitch
  kRightAngles = 9, // right sole yaw, roll, pitch
  kComPosition = 12,
  kKinematicsSize = 15,
};

struct Estimator
{
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex frames[2] = {0, 0};
  double c[kConfigSize] = {};
  double *buffer[kBufferCount] = {};
};

// Python's max(a, b) and min(a, b): the first unless the second is larger (smaller).
inline double py_max(double a, double b) { return b > a ? b : a; }
inline double py_min(double a, double b) { return b < a ? b : a; }

// The soles and the CoM of q into kKinematics (ComEstimator._python_kinematics).
inline void kinematics(Estimator &e)
{
  const pinocchio::Model &model = e.model;
  pinocchio::Data &data = e.data;
  const Eigen::Map<const Eigen::VectorXd> q(e.buffer[kQ], model.nq);
  pinocchio::forwardKinematics(model, data, q);
  double *out = e.buffer[kKinematics];
  for (int side = 0; side < 2; ++side)
  {
    const pinocchio::SE3 &placement = pinocchio::updateFramePlacement(model, data, e.frames[side]);
    for (int k = 0; k < 3; ++k)
      out[kLeftSole + 3 * side + k] = placement.translation()[k];
    const Eigen::Matrix3d &r = placement.rotation();
    double *angles = out + kLeftAngles + 3 * side;
    angles[0] = std::atan2(r(1, 0), r(0, 0));
    angles[1] = std::atan2(r(2, 1), r(2, 2));
    angles[2] = -std::asin(py_max(-1.0, py_min(1.0, r(2, 0))));
  }
  const Eigen::Vector3d &com = pinocchio::centerOfMass(model, data, pinocchio::POSITION, false);
  for (int k = 0; k < 3; ++k)
    out[kComPosition + k] = com[k];
}

// One tick (ComEstimator.update after q is written).
inline void update(Estimator &e)
{
  kinematics(e);
  const double *c = e.c, *kin = e.buffer[kKinematics], *w = e.buffer[kWrenches];
  double *state = e.buffer[kState];
  const double *feet[2] = {kin + kLeftSole, kin + kRightSole};
  // the anchor: the more loaded foot (left on a tie), changed past 1.2 times its load
  const double force_left = w[2], force_right = w[6 + 2];
  int anchor = static_cast<int>(state[0]);
  const int stance = force_right > force_left ? 1 : 0;
  const double anchor_force = anchor == 0 ? force_left : force_right;
  if (stance != anchor && py_max(force_left, force_right) > 1.2 * anchor_force)
  {
    for (int k = 0; k < 3; ++k)
      state[1 + k] = state[1 + k] - feet[anchor][k] + feet[stance][k];
    anchor = stance;
    state[0] = anchor;
  }
  double base[3];
  for (int k = 0; k < 3; ++k)
    base[k] = state[1 + k] - feet[anchor][k];
  double *soles = e.buffer[kSoles], *tilts = e.buffer[kSoleTilts];
  for (int side = 0; side < 2; ++side)
  {
    const double *angles = kin + kLeftAngles + 3 * side;
    for (int k = 0; k < 3; ++k)
      soles[4 * side + k] = feet[side][k] + base[k];
    soles[4 * side + 3] = angles[0];
    tilts[2 * side] = angles[1];
    tilts[2 * side + 1] = angles[2];
  }
  double p[3];
  for (int k = 0; k < 3; ++k)
    p[k] = kin[kComPosition + k] + base[k];
  // the ZMP (sim.maths.zmp_of_wrenches)
  double *zmp = e.buffer[kZmp];
  const double force_z = w[2] + w[6 + 2];
  if (force_z < c[kZmpMinForce])
    zmp[0] = zmp[1] = std::numeric_limits<double>::quiet_NaN();
  else
  {
    double torque_x = 0.0, torque_y = 0.0;
    for (int side = 0; side < 2; ++side)
    {
      const double sx = soles[4 * side], sy = soles[4 * side + 1], sz = soles[4 * side + 2];
      const double *f = w + 6 * side;
      torque_x += f[3] + sy * f[2] - sz * f[1];
      torque_y += f[4] + sz * f[0] - sx * f[2];
    }
    zmp[0] = -torque_y / force_z;
    zmp[1] = torque_x / force_z;
  }
  double *odometry = e.buffer[kOdometryCom], *velocity = e.buffer[kComVelocity];
  double *lipm_c = e.buffer[kLipmPosition], *lipm_v = e.buffer[kLipmVelocity];
  const bool started = state[4] != 0.0;
  double v[3];
  if (!started)
  {
    v[0] = v[1] = v[2] = 0.0;
    lipm_c[0] = p[0];
    lipm_c[1] = p[1];
    lipm_v[0] = lipm_v[1] = 0.0;
  }
  else  // the finite difference, low-passed
    for (int k = 0; k < 3; ++k)
      v[k] = velocity[k] + c[kAlpha] * ((p[k] - odometry[k]) / c[kDt] - velocity[k]);
  for (int k = 0; k < 3; ++k)
    odometry[k] = p[k];
  if (c[kKalman] != 0.0)
  {
    if (started)  // LipmKalmanFilter.update: predict with the ZMP (NaN: unmeasured), correct
      for (int axis = 0; axis < 2; ++axis)
      {
        const double ca = lipm_c[axis], va = lipm_v[axis];
        const double zmp_axis = std::isfinite(zmp[axis]) ? zmp[axis] : ca;
        const double c_pred = c[kA11] * ca + c[kA12] * va + c[kB1] * zmp_axis;
        const double v_pred = c[kA21] * ca + c[kA22] * va + c[kB2] * zmp_axis;
        const double innovation = p[axis] - c_pred;
        lipm_c[axis] = c_pred + c[kK1] * innovation;
        lipm_v[axis] = v_pred + c[kK2] * innovation;
        p[axis] = lipm_c[axis];
        v[axis] = lipm_v[axis];
      }
    else
    {
      v[0] = lipm_v[0];
      v[1] = lipm_v[1];
    }
  }
  double *com = e.buffer[kCom];
  for (int k = 0; k < 3; ++k)
  {
    com[k] = p[k];
    velocity[k] = v[k];
  }
  state[4] = 1.0;
}
}  // namespace sim_estimator
