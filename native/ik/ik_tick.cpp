// One 1 kHz tick of sim's whole-body IK in C++: the maths of
// src/sim/controller/ik/solver.py with its default tasks (CoM, left sole, right sole,
// torso orientation, posture), over the same reduced Pinocchio model.
//
// The model comes from Python as Pinocchio's own serialisation (Model.saveToString), so it
// is the model the Python IK built, not a second parse of the URDF. Every array the tick
// reads or writes belongs to the Python solver (NumPy buffers, C order), so its properties
// (error, jacobian, v, q) stay what they are with the Python tick. A plain C interface
// (ctypes on the Python side) keeps Python's and this library's C++ ABIs apart.
//
// The tick, as in solver.py:
//   computeJointJacobians(q); each task's rows J_i, e_i, K_i e_i + xdot_i*;
//   H = (W^1/2 J)^T (W^1/2 J) + diag(damping + posture weight),
//   g = (W^1/2 J)^T W^1/2 (K e + xdot*) + w_p K_p (q_ref - q_j);
//   v = H^-1 g (Cholesky; H is positive definite); if v_j is within the joint velocity
//   bounds, q <- q (+) v dt here; otherwise the caller solves the box QP and calls
//   sim_ik_integrate.

#include <cmath>
#include <cstdint>
#include <exception>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "pinocchio/algorithm/center-of-mass.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/serialization.hpp"
#include "pinocchio/spatial.hpp"

#include "estimator.hpp"

namespace
{
using Eigen::Index;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using VecMap = Eigen::Map<Eigen::VectorXd>;
using RowMap = Eigen::Map<RowMatrix>;

constexpr Index kRows = 18;  // CoM 3, left sole 6, right sole 6, torso 3

// Where the targets sit in the caller's flat buffer (doubles).
enum TargetOffset : Index
{
  kCom = 0,
  kComVel = 3,
  kLeft = 6,
  kLeftTwist = 9,
  kRight = 15,
  kRightTwist = 18,
  kLeftRotation = 24,   // 3x3, C order, read when the left rotation is given
  kRightRotation = 33,  // 3x3, C order
  // or, with kAnglesFlag: yaw, roll, pitch of each sole (R = Rz(yaw) Ry(pitch) Rx(roll))
  kLeftAngles = 24,
  kRightAngles = 27,
  kTargetSize = 42,
};

// The scalars of IkConfig the tick uses, in this order.
enum ConfigIndex
{
  kDt,
  kComGain,
  kSoleGain,
  kTorsoGain,
  kPostureGain,
  kComWeight,
  kSolePositionWeight,
  kSoleOrientationWeight,
  kTorsoWeight,
  kPostureWeight,
  kDamping,
  kComMaxError,
  kConfigSize,
};

// The caller's buffers, in this order (all float64, C order).
enum BufferIndex
{
  kQ,              // reduced q (nq)
  kQFull,          // full q (nq_full), written at full_index
  kJacobian,       // stacked task Jacobian (18, nv)
  kError,          // stacked task errors (18)
  kTaskVelocity,   // stacked K e + xdot*, weighted by W^1/2 after the tick (18)
  kHessian,        // H (nv, nv)
  kGradient,       // g (nv)
  kV,              // v (nv)
  kBounds,         // lower then upper joint velocity bounds (2, nv - 6)
  kPositionLimits, // lower then upper joint position limits (2, nv - 6)
  kVelocityLimit,  // scaled joint velocity limits (nv - 6)
  kPostureRef,     // posture reference of the joints (nq - 7)
  kTargets,        // the targets (kTargetSize)
  kBufferCount,
};

struct Ik
{
  pinocchio::Model model;
  pinocchio::Data data;
  Index nq = 0, nv = 0, nj = 0, nq_full = 0;
  pinocchio::FrameIndex left = 0, right = 0, torso = 0;
  double c[kConfigSize] = {};
  double *buffer[kBufferCount] = {};
  const std::int64_t *full_index = nullptr;
  // scratch, sized once
  Eigen::Matrix<double, 6, Eigen::Dynamic> frame_jacobian;
  RowMatrix weighted;
  Eigen::VectorXd sqrt_weight, regulariser, step, q_next;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::MatrixXd hessian;

  VecMap vec(BufferIndex which, Index size) { return VecMap(buffer[which], size); }
};

// sim_ik_tick's flags: which sole rotations are given, and how.
enum TickFlag : int
{
  kLeftRotationFlag = 1,   // the left rotation at kLeftRotation
  kRightRotationFlag = 2,  // the right rotation at kRightRotation
  kAnglesFlag = 4,         // both soles as yaw, roll, pitch at kLeftAngles, kRightAngles
};

// Rz(yaw) Ry(pitch) Rx(roll), as sim.maths.sole_rotation writes it.
Eigen::Matrix3d sole_rotation(const double *yaw_roll_pitch)
{
  const double cy = std::cos(yaw_roll_pitch[0]), sy = std::sin(yaw_roll_pitch[0]);
  const double cp = std::cos(yaw_roll_pitch[2]), sp = std::sin(yaw_roll_pitch[2]);
  const double cr = std::cos(yaw_roll_pitch[1]), sr = std::sin(yaw_roll_pitch[1]);
  Eigen::Matrix3d r;
  r << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
    sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,     //
    -sp, cp * sr, cp * cr;
  return r;
}

// Rz(yaw), as sim.controller.ik.task.yaw_rotation writes it.
Eigen::Matrix3d yaw_rotation(double yaw)
{
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}

// The target rotation of one sole: given, from its angles, or Rz(yaw).
Eigen::Matrix3d sole_target(const double *t, int flags, bool left, double yaw)
{
  if (flags & kAnglesFlag)
    return sole_rotation(t + (left ? kLeftAngles : kRightAngles));
  if (flags & (left ? kLeftRotationFlag : kRightRotationFlag))
    return Eigen::Matrix3d(Eigen::Map<const RowMatrix3>(t + (left ? kLeftRotation : kRightRotation)));
  return yaw_rotation(yaw);
}

// The frame's LOCAL_WORLD_ALIGNED Jacobian (updates data.oMf[frame], as in Python).
const Eigen::Matrix<double, 6, Eigen::Dynamic> &frame_jacobian(Ik &ik, pinocchio::FrameIndex frame)
{
  ik.frame_jacobian.setZero();
  pinocchio::getFrameJacobian(
    ik.model, ik.data, frame, pinocchio::LOCAL_WORLD_ALIGNED, ik.frame_jacobian);
  return ik.frame_jacobian;
}

// One sole's rows: Jacobian, error (position, log(R* R^T)), K e + twist.
void sole_rows(
  Ik &ik, pinocchio::FrameIndex frame, Index row, const double *position, const double *twist,
  const Eigen::Matrix3d &rotation_target, RowMap &jacobian, VecMap &error, VecMap &velocity)
{
  jacobian.middleRows(row, 6) = frame_jacobian(ik, frame);
  const pinocchio::SE3 &placement = ik.data.oMf[frame];
  for (Index k = 0; k < 3; ++k)
    error[row + k] = position[k] - placement.translation()[k];
  const Eigen::Matrix3d rotation_error = rotation_target * placement.rotation().transpose();
  error.segment<3>(row + 3) = pinocchio::log3(rotation_error);
  for (Index k = 0; k < 6; ++k)
    velocity[row + k] = error[row + k] * ik.c[kSoleGain] + twist[k];
}

// An exception's message into the caller's buffer of error_size bytes.
void write_error(const std::exception &e, char *error, std::int64_t error_size)
{
  if (error_size > 0)
  {
    std::string message(e.what());
    message.resize(std::min<std::size_t>(message.size(), error_size - 1));
    std::copy(message.begin(), message.end(), error);
    error[message.size()] = '\0';
  }
}

void integrate(Ik &ik)
{
  VecMap q = ik.vec(kQ, ik.nq), v = ik.vec(kV, ik.nv);
  ik.step.noalias() = v * ik.c[kDt];
  pinocchio::integrate(ik.model, q, ik.step, ik.q_next);
  q = ik.q_next;
  double *q_full = ik.buffer[kQFull];
  for (Index i = 0; i < ik.nq; ++i)
    q_full[ik.full_index[i]] = q[i];
}

}  // namespace

#define SIM_IK_API __attribute__((visibility("default")))

extern "C" {

// Build the solver. Returns a handle, or null (message in `error`, `error_size` bytes).
//   model_text: Pinocchio's Model.saveToString() of the reduced model;
//   frames: left sole, right sole and torso frame ids in that model;
//   config: kConfigSize scalars (ConfigIndex); buffers: kBufferCount pointers;
//   full_index: where each reduced q entry sits in the full q (nq entries); nq_full.
SIM_IK_API void *sim_ik_create(
  const char *model_text, const std::int64_t *frames, const double *config, double **buffers,
  const std::int64_t *full_index, std::int64_t nq_full, char *error, std::int64_t error_size)
{
  try
  {
    Ik *ik = new Ik;
    ik->model.loadFromString(std::string(model_text));
    ik->data = pinocchio::Data(ik->model);
    ik->nq = ik->model.nq;
    ik->nv = ik->model.nv;
    ik->nj = ik->nv - 6;
    ik->nq_full = nq_full;
    ik->left = frames[0];
    ik->right = frames[1];
    ik->torso = frames[2];
    for (int i = 0; i < kConfigSize; ++i)
      ik->c[i] = config[i];
    for (int i = 0; i < kBufferCount; ++i)
      ik->buffer[i] = buffers[i];
    ik->full_index = full_index;
    const Index nv = ik->nv;
    ik->frame_jacobian.setZero(6, nv);
    ik->weighted.setZero(kRows, nv);
    ik->sqrt_weight.resize(kRows);
    const double w[4] = {
      ik->c[kComWeight], ik->c[kSolePositionWeight], ik->c[kSoleOrientationWeight],
      ik->c[kTorsoWeight]};
    ik->sqrt_weight << Eigen::Vector3d::Constant(std::sqrt(w[0])),
      Eigen::Vector3d::Constant(std::sqrt(w[1])), Eigen::Vector3d::Constant(std::sqrt(w[2])),
      Eigen::Vector3d::Constant(std::sqrt(w[1])), Eigen::Vector3d::Constant(std::sqrt(w[2])),
      Eigen::Vector3d::Constant(std::sqrt(w[3]));
    ik->regulariser = Eigen::VectorXd::Constant(nv, ik->c[kDamping]);
    ik->regulariser.tail(ik->nj).array() += ik->c[kPostureWeight];
    ik->step.setZero(nv);
    ik->q_next.setZero(ik->nq);
    ik->hessian.setZero(nv, nv);
    ik->llt = Eigen::LLT<Eigen::MatrixXd>(nv);
    return ik;
  }
  catch (const std::exception &e)
  {
    write_error(e, error, error_size);
    return nullptr;
  }
}

// The Pinocchio version this library was compiled against: its C++ ABI must be the one
// loaded at run time (libpinocchio_default.so carries no version in its name).
SIM_IK_API const char *sim_ik_pinocchio_version() { return PINOCCHIO_VERSION; }

SIM_IK_API void sim_ik_destroy(void *handle) { delete static_cast<Ik *>(handle); }

// nq, nv and the number of frames of the loaded model (for the caller's checks).
SIM_IK_API void sim_ik_sizes(void *handle, std::int64_t *out)
{
  const Ik &ik = *static_cast<Ik *>(handle);
  out[0] = ik.nq;
  out[1] = ik.nv;
  out[2] = ik.model.nframes;
}

// One tick. flags (TickFlag): bit 0 the left sole rotation is given, bit 1 the right one,
// bit 2 both soles' yaw, roll and pitch are given instead (the rotations made here).
// Returns 0 when v is within the bounds (q integrated), 1 when a bound is active (H, g and
// the bounds written; the caller solves the box QP, then calls sim_ik_integrate).
SIM_IK_API int sim_ik_tick(
  void *handle, double left_yaw, double right_yaw, double torso_yaw, double torso_yaw_rate,
  int flags)
{
  Ik &ik = *static_cast<Ik *>(handle);
  const Index nq = ik.nq, nv = ik.nv, nj = ik.nj;
  const double *t = ik.buffer[kTargets];
  VecMap q = ik.vec(kQ, nq);
  RowMap jacobian(ik.buffer[kJacobian], kRows, nv);
  VecMap error = ik.vec(kError, kRows), velocity = ik.vec(kTaskVelocity, kRows);

  pinocchio::computeJointJacobians(ik.model, ik.data, q);
  // CoM: Jacobian, error, K e (clipped to com_max_error_m in norm) + feedforward
  jacobian.topRows(3) = pinocchio::jacobianCenterOfMass(ik.model, ik.data, false);
  for (Index k = 0; k < 3; ++k)
    error[k] = t[kCom + k] - ik.data.com[0][k];
  const double norm = std::sqrt(error.head<3>().dot(error.head<3>()));
  const double scale = norm > 0.0 ? std::min(1.0, ik.c[kComMaxError] / norm) : 1.0;
  for (Index k = 0; k < 3; ++k)
    velocity[k] = error[k] * (ik.c[kComGain] * scale) + t[kComVel + k];
  // soles
  const Eigen::Matrix3d left_target = sole_target(t, flags, true, left_yaw);
  const Eigen::Matrix3d right_target = sole_target(t, flags, false, right_yaw);
  sole_rows(ik, ik.left, 3, t + kLeft, t + kLeftTwist, left_target, jacobian, error, velocity);
  sole_rows(ik, ik.right, 9, t + kRight, t + kRightTwist, right_target, jacobian, error, velocity);
  // torso orientation: the angular rows
  jacobian.middleRows(15, 3) = frame_jacobian(ik, ik.torso).bottomRows(3);
  const Eigen::Matrix3d torso_error =
    yaw_rotation(torso_yaw) * ik.data.oMf[ik.torso].rotation().transpose();
  error.segment<3>(15) = pinocchio::log3(torso_error);
  for (Index k = 0; k < 3; ++k)
    velocity[15 + k] = error[15 + k] * ik.c[kTorsoGain];
  velocity[17] += torso_yaw_rate;

  // normal equations
  ik.weighted = ik.sqrt_weight.asDiagonal() * jacobian;
  Eigen::Map<Eigen::MatrixXd> hessian(ik.buffer[kHessian], nv, nv);  // symmetric: any order
  ik.hessian.noalias() = ik.weighted.transpose() * ik.weighted;
  ik.hessian.diagonal() += ik.regulariser;
  hessian = ik.hessian;
  velocity.array() *= ik.sqrt_weight.array();
  VecMap gradient = ik.vec(kGradient, nv);
  gradient.noalias() = ik.weighted.transpose() * velocity;
  const double posture_scale = ik.c[kPostureWeight] * ik.c[kPostureGain];
  const double *q_ref = ik.buffer[kPostureRef];
  for (Index j = 0; j < nj; ++j)
    gradient[6 + j] += (q_ref[j] - q[7 + j]) * posture_scale;

  // joint velocity bounds: position limits over dt, within the velocity limits
  double *bounds = ik.buffer[kBounds];
  const double *limits = ik.buffer[kPositionLimits], *v_max = ik.buffer[kVelocityLimit];
  for (Index row = 0; row < 2; ++row)
    for (Index j = 0; j < nj; ++j)
    {
      double b = (limits[row * nj + j] - q[7 + j]) / ik.c[kDt];
      b = std::max(b, -v_max[j]);
      bounds[row * nj + j] = std::min(b, v_max[j]);
    }

  VecMap v = ik.vec(kV, nv);
  ik.llt.compute(ik.hessian);
  v = gradient;
  ik.llt.solveInPlace(v);
  for (Index j = 0; j < nj; ++j)
    if (!(v[6 + j] >= bounds[j] && v[6 + j] <= bounds[nj + j]))
      return 1;
  integrate(ik);
  return 0;
}

// q <- q (+) v dt with the caller's v (after its box QP), and the full q.
SIM_IK_API void sim_ik_integrate(void *handle) { integrate(*static_cast<Ik *>(handle)); }

// The estimator (estimator.hpp) on the full model: model_text is its Model.saveToString(),
// frames the left and right sole frame ids, config sim_estimator::kConfigSize scalars,
// buffers sim_estimator::kBufferCount pointers. Null on error (message in `error`).
SIM_IK_API void *sim_estimator_create(
  const char *model_text, const std::int64_t *frames, const double *config, double **buffers,
  char *error, std::int64_t error_size)
{
  try
  {
    auto *estimator = new sim_estimator::Estimator;
    estimator->model.loadFromString(std::string(model_text));
    estimator->data = pinocchio::Data(estimator->model);
    estimator->frames[0] = frames[0];
    estimator->frames[1] = frames[1];
    for (int i = 0; i < sim_estimator::kConfigSize; ++i)
      estimator->c[i] = config[i];
    for (int i = 0; i < sim_estimator::kBufferCount; ++i)
      estimator->buffer[i] = buffers[i];
    return estimator;
  }
  catch (const std::exception &e)
  {
    write_error(e, error, error_size);
    return nullptr;
  }
}

SIM_IK_API void sim_estimator_destroy(void *handle)
{
  delete static_cast<sim_estimator::Estimator *>(handle);
}

// nq and the number of frames of the loaded model (for the caller's checks).
SIM_IK_API void sim_estimator_sizes(void *handle, std::int64_t *out)
{
  const auto &estimator = *static_cast<sim_estimator::Estimator *>(handle);
  out[0] = estimator.model.nq;
  out[1] = estimator.model.nframes;
}

// One tick of the estimator, from the q and wrenches in its buffers.
SIM_IK_API void sim_estimator_update(void *handle)
{
  sim_estimator::update(*static_cast<sim_estimator::Estimator *>(handle));
}

// The kinematics of the q in its buffer alone, into its kinematics buffer.
SIM_IK_API void sim_estimator_kinematics(void *handle)
{
  sim_estimator::kinematics(*static_cast<sim_estimator::Estimator *>(handle));
}

}  // extern "C"
