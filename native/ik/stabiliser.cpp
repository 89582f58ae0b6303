// The stabiliser's tick in C++: src/sim/controller/stabiliser.py's Stabiliser.update (its
// steps 1-4: DCM feedback, the CoP distribution, the ankle damping, the force difference),
// the same scalar maths in the same order as the Python floats, so its output is the
// Python one to the last bit (tests/test_stabiliser_native.py). Every array is the
// caller's (NumPy, C order). No Pinocchio here: this file compiles in about a second.

#include <cmath>
#include <cstdint>

namespace
{
// The scalars the tick uses, in this order (StabiliserConfig and the robot's).
enum ConfigIndex
{
  kDt,
  kOmega,
  kEnabled,
  kDcmGain,
  kDcmIntegralGain,
  kDcmIntegralLeak,
  kDcmIntegralMax,
  kInnerHalfX,  // the sole's half extents less the margin
  kInnerHalfY,
  kFootDamping,
  kFootTiltRateMax,
  kFootTiltMax,
  kFootTiltLeak,
  kForceDifferenceGain,
  kForceDifferenceLeak,
  kForceDifferenceMax,
  kContactForce,
  kWeight,
  kHoldEdgeCop,  // 1: the ankle leaves a CoP on an edge the DCM feedback wants it beyond
  kConfigSize,
};

// The caller's float64 buffers, in this order.
enum BufferIndex
{
  kEstimatePosition,  // ComEstimate.position_m (3)
  kEstimateVelocity,  // ComEstimate.velocity_m_s (3)
  kReferenceCom,      // WalkReference.com (3, 3)
  kReferenceZmp,      // WalkReference.zmp (2)
  kReferenceSoles,    // WalkReference.sole_pose (2, 4)
  kWrenches,          // this tick's wrenches (2, 6)
  kDcmIntegral,       // the state: the DCM error's integral (2)
  kDcmError,          // the outputs (StabiliserOutput): dcm_error (2)
  kZmpDesired,        // zmp_desired (2)
  kFootTilt,          // foot_tilt (2, 2)
  kFootHeight,        // foot_height (2)
  kLoadRatio,         // left_load_ratio (1)
  kState,             // planned left and right contacts (1 or 0), the landing foot (-1: none)
  kBufferCount,
};

// The caller's boolean buffers (NumPy bool, one byte each), in this order.
enum FlagIndex
{
  kInContact,         // WalkReference.in_contact (2)
  kScheduledContact,  // WalkReference.scheduled_contact (2)
  kFlagCount,
};

struct Stabiliser
{
  double c[kConfigSize] = {};
  double *buffer[kBufferCount] = {};
  const std::uint8_t *flag[kFlagCount] = {};
};

// Python's max(a, b) and min(a, b): the first unless the second is larger (smaller).
inline double py_max(double a, double b) { return b > a ? b : a; }
inline double py_min(double a, double b) { return b < a ? b : a; }
inline double clip(double value, double limit) { return py_min(limit, py_max(-limit, value)); }

// Stabiliser._nearest_in_sole: the point of the shrunk sole (x, y, z, yaw) nearest p.
void nearest_in_sole(const Stabiliser &st, const double *p, const double *sole, double *out)
{
  const double c = std::cos(sole[3]), s = std::sin(sole[3]);
  const double dx = p[0] - sole[0], dy = p[1] - sole[1];
  const double hx = st.c[kInnerHalfX], hy = st.c[kInnerHalfY];
  const double lx = py_min(hx, py_max(-hx, c * dx + s * dy));
  const double ly = py_min(hy, py_max(-hy, -s * dx + c * dy));
  out[0] = sole[0] + c * lx - s * ly;
  out[1] = sole[1] + s * lx + c * ly;
}

// Stabiliser._hold_edge: per sole axis, zero the torque error that would pull a measured CoP
// back from beyond the shrunk sole when the desired ZMP is beyond it on the same side.
void hold_edge(const Stabiliser &st, double *errors, const double *desired, double cop_x,
               double cop_y, const double *sole)
{
  const double c = std::cos(sole[3]), s = std::sin(sole[3]);
  const double dx = desired[0] - sole[0], dy = desired[1] - sole[1];
  const double px = cop_x - sole[0], py = cop_y - sole[1];
  const double local_desired[2] = {c * dx + s * dy, -s * dx + c * dy};  // along, across
  const double local_cop[2] = {c * px + s * py, -s * px + c * py};
  const double inner_half[2] = {st.c[kInnerHalfX], st.c[kInnerHalfY]};
  // the roll error (index 0) moves the CoP across the sole (axis 1), the pitch error along it
  const int pairs[2][2] = {{0, 1}, {1, 0}};
  for (const auto &pair : pairs)
  {
    const int error_index = pair[0], axis = pair[1];
    const double half = inner_half[axis], wanted = local_desired[axis], at = local_cop[axis];
    if ((wanted > half && at > half) || (wanted < -half && at < -half))
      errors[error_index] = 0.0;
  }
}

void update(Stabiliser &st)
{
  const double *c = st.c;
  double *const *b = st.buffer;
  const double dt = c[kDt], omega = c[kOmega];
  const double *position = b[kEstimatePosition], *velocity = b[kEstimateVelocity];
  const double *com = b[kReferenceCom], *soles = b[kReferenceSoles], *forces = b[kWrenches];
  const std::uint8_t *planned = st.flag[kInContact], *scheduled = st.flag[kScheduledContact];
  double *state = b[kState];
  bool loaded[2];
  for (int side = 0; side < 2; ++side)
  {
    loaded[side] = forces[6 * side + 2] > c[kContactForce] && planned[side];
    if (planned[side] && state[side] == 0.0)
      state[2] = side;  // the foot that touched down last by the plan
    state[side] = planned[side] ? 1.0 : 0.0;
  }
  const int landing = static_cast<int>(state[2]);
  const double xi_error[2] = {
    position[0] + velocity[0] / omega - (com[0] + com[3] / omega),
    position[1] + velocity[1] / omega - (com[1] + com[4] / omega)};
  b[kDcmError][0] = xi_error[0];
  b[kDcmError][1] = xi_error[1];
  if (c[kEnabled] == 0.0)
    return;
  // 1. DCM feedback -> desired ZMP
  double *integral = b[kDcmIntegral];
  for (int axis = 0; axis < 2; ++axis)
  {
    const double value =
      integral[axis] + dt * (xi_error[axis] - integral[axis] / c[kDcmIntegralLeak]);
    integral[axis] = clip(value, c[kDcmIntegralMax]);
  }
  const double proportional = 1.0 + c[kDcmGain] / omega;
  const double integral_gain = c[kDcmIntegralGain] / omega;
  const double *zmp_ref = b[kReferenceZmp];
  double zmp_desired[2];
  for (int axis = 0; axis < 2; ++axis)
    zmp_desired[axis] =
      zmp_ref[axis] + proportional * xi_error[axis] + integral_gain * integral[axis];
  // 2. distribution: each foot's CoP target, and the load ratio
  double targets[2][2];
  for (int side = 0; side < 2; ++side)
    nearest_in_sole(st, zmp_desired, soles + 4 * side, targets[side]);
  double ratio;
  double *zmp_out = b[kZmpDesired];
  if (planned[0] && planned[1])
  {
    const double ax = soles[0] - soles[4], ay = soles[1] - soles[5];
    const double along = (zmp_desired[0] - soles[4]) * ax + (zmp_desired[1] - soles[5]) * ay;
    ratio = py_min(1.0, py_max(0.0, along / (ax * ax + ay * ay)));
    zmp_out[0] = zmp_desired[0];
    zmp_out[1] = zmp_desired[1];
  }
  else
  {
    ratio = planned[0] ? 1.0 : 0.0;
    const double *target = targets[planned[0] ? 0 : 1];
    zmp_out[0] = target[0];
    zmp_out[1] = target[1];
  }
  b[kLoadRatio][0] = ratio;
  // 3. foot damping: tilt each loaded ankle toward its CoP target
  const double rate_max = c[kFootTiltRateMax], tilt_max = c[kFootTiltMax];
  for (int side = 0; side < 2; ++side)
  {
    double *tilt = b[kFootTilt] + 2 * side;
    const double *sole = soles + 4 * side, *force = forces + 6 * side;
    if (loaded[side])
    {
      const double fz = force[2];
      const double cop_x = sole[0] - force[4] / fz;
      const double cop_y = sole[1] + force[3] / fz;
      // torque error in the world frame (about x, about y), then in the sole's
      const double tx = fz * (cop_y - targets[side][1]);
      const double ty = -fz * (cop_x - targets[side][0]);
      const double cy = std::cos(sole[3]), sy = std::sin(sole[3]);
      double errors[2] = {cy * tx + sy * ty, -sy * tx + cy * ty};
      if (c[kHoldEdgeCop] != 0.0)
        hold_edge(st, errors, zmp_desired, cop_x, cop_y, sole);
      for (int i = 0; i < 2; ++i)
      {
        const double rate = clip(c[kFootDamping] * errors[i], rate_max);
        tilt[i] = clip(tilt[i] + dt * rate, tilt_max);
      }
    }
    else
    {
      const double leak = dt / c[kFootTiltLeak];
      tilt[0] -= leak * tilt[0];
      tilt[1] -= leak * tilt[1];
    }
  }
  // 4. foot force difference in double support
  double *heights = b[kFootHeight];
  double dz = 0.0;
  const bool scheduled_double = scheduled[0] && scheduled[1];
  const double weight = c[kWeight], gain = c[kForceDifferenceGain];
  if (loaded[0] && loaded[1] && scheduled_double)
  {
    const double desired_difference = (2.0 * ratio - 1.0) * weight;
    const double measured_difference = forces[2] - forces[6 + 2];
    dz = gain * (desired_difference - measured_difference);
  }
  const double height_max = c[kForceDifferenceMax], leak = dt / c[kForceDifferenceLeak];
  const double signs[2] = {-0.5, 0.5};
  for (int side = 0; side < 2; ++side)
  {
    double value = heights[side] + dt * signs[side] * dz;
    if (side == landing && scheduled_double && !loaded[side])
    {
      // the landing foot bears nothing in double support: lowered toward its share
      const double share = (side == 0 ? ratio : 1.0 - ratio) * weight;
      value -= dt * gain * (share - py_max(0.0, forces[6 * side + 2]));
    }
    value -= leak * value;
    heights[side] = clip(value, height_max);
  }
}
}  // namespace

#define SIM_STABILISER_API __attribute__((visibility("default")))

extern "C" {

// The stabiliser: config kConfigSize scalars, buffers kBufferCount float64 pointers, flags
// kFlagCount bool pointers (all kept: the caller's arrays must outlive the handle).
SIM_STABILISER_API void *sim_stabiliser_create(
  const double *config, double **buffers, const std::uint8_t **flags)
{
  auto *st = new Stabiliser;
  for (int i = 0; i < kConfigSize; ++i)
    st->c[i] = config[i];
  for (int i = 0; i < kBufferCount; ++i)
    st->buffer[i] = buffers[i];
  for (int i = 0; i < kFlagCount; ++i)
    st->flag[i] = flags[i];
  return st;
}

SIM_STABILISER_API void sim_stabiliser_destroy(void *handle)
{
  delete static_cast<Stabiliser *>(handle);
}

// One tick from the buffers (steps 1-4 of Stabiliser.update).
SIM_STABILISER_API void sim_stabiliser_update(void *handle)
{
  update(*static_cast<Stabiliser *>(handle));
}

}  // extern "C"
