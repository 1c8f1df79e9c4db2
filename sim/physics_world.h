#pragma once
/// @file physics_world.h
/// @brief The rigid-body side of the simulator: a zero-gravity Box2D world with static walls and
/// one dynamic circular robot. Box2D stays behind the pimpl; no Box2D type appears here.
#include <cstddef>
#include <memory>
#include <vector>

#include "core/pose2.h"
#include "sim/path_follower.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Each WallConfig becomes a static box (the segment from->to, thickness_m across it); the robot
/// is a dynamic circle of RobotConfig::radius_m, frictionless and inelastic, so a wall stops the
/// motion into it and lets the robot slide along it.
///
/// The caller owns the true pose. step() returns the pose after one step of the unicycle command:
/// without contact that is the exact (double precision) unicycle step, move `v·dt` along the
/// heading and then turn `ω·dt`, which is what Box2D integrates too, only in float; when a wall
/// touched or deflected the robot it is Box2D's resolved pose. A step that moves more than
/// kPhysicsMaxTranslationM or turns more than kPhysicsMaxRotationRad (sim_options.h), which Box2D
/// would silently slow down, is integrated in physicsSubsteps() world steps with the velocity
/// along the step's starting heading: the same step, and contacts are resolved in every sub-step.
class PhysicsWorld {
 public:
  PhysicsWorld(const WorldConfig& world, const RobotConfig& robot);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  /// Advances the world by `dt_s` [s] from `world_T_robot` under `cmd`; returns the new true pose.
  Pose2 step(const Pose2& world_T_robot, const DriveCommand& cmd, double dt_s);

  /// True when the last step() took Box2D's pose because a wall was involved.
  bool lastStepHadContact() const;

  /// Number of walls (indices into WorldConfig::walls).
  std::size_t wallCount() const;
  /// Replaces `*walls` with the indices (into WorldConfig::walls, ascending) of the walls the
  /// segment a -> b enters, found by a Box2D ray cast; the robot's body is ignored. A wall is
  /// listed once however the segment crosses it. An end point inside a wall counts only from the
  /// other side (Box2D reports a ray entering a shape, not one leaving it). A segment shorter than
  /// 1 µm crosses nothing.
  void wallsCrossed(const Vec2& a, const Vec2& b, std::vector<std::size_t>* walls) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rolab::sim
