#include "sim/physics_world.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>

#include "core/arc.h"
#include "core/assert.h"

namespace rolab::sim {
namespace {
// Box2D's solver iteration counts as recommended by its manual for 2.4.
constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
// Box2D polygons need a non-degenerate extent; a zero-length wall becomes a small post.
constexpr double kMinHalfExtentM = 0.005;
// How far Box2D's float pose may stray from the exact unicycle step and still count as free
// motion: float rounding is ~1e-7 relative, a wall's push is at least a millimetre per second of
// blocked speed times dt, far above this.
constexpr double kFreeMotionTolM = 1e-4;
constexpr double kFreeMotionTolRad = 1e-5;

// Below this a ray has no direction; Box2D asserts on zero-length rays.
constexpr double kMinRayLengthM = 1e-6;

// sim_options.h states the engine's per-step limits for the loader's estimates; they must be Box2D's.
static_assert(kPhysicsMaxTranslationM == static_cast<double>(b2_maxTranslation));
static_assert(static_cast<float>(kPhysicsMaxRotationRad) == b2_maxRotation);

// Whether Box2D would take one world step of h [s] at velocity (v, w) as it is: its island solver
// scales the velocity down when h·|v| > b2_maxTranslation or h·|w| > b2_maxRotation, computed in
// float exactly like this.
bool withinOneWorldStep(float h, const b2Vec2& v, float w) {
  const b2Vec2 translation = h * v;
  const float rotation = h * w;
  return b2Dot(translation, translation) <= b2_maxTranslationSquared && rotation * rotation <= b2_maxRotationSquared;
}

b2Vec2 toB2(double x, double y) { return {static_cast<float>(x), static_cast<float>(y)}; }

// Collects every wall fixture along the ray. Wall fixtures carry their index + 1 as user data, so
// the robot's fixture (user data 0) is told apart without a second lookup.
class WallCollector final : public b2RayCastCallback {
 public:
  explicit WallCollector(std::vector<std::size_t>* walls) : walls_(walls) {}
  float ReportFixture(b2Fixture* fixture, const b2Vec2&, const b2Vec2&, float) override {
    const std::uintptr_t tag = fixture->GetUserData().pointer;
    if (tag == 0) return -1.0f;  // the robot: ignore and go on
    walls_->push_back(static_cast<std::size_t>(tag - 1));
    return 1.0f;  // do not clip: every wall on the segment counts
  }

 private:
  std::vector<std::size_t>* walls_;
};
}  // namespace

struct PhysicsWorld::Impl {
  b2World world{b2Vec2(0.0f, 0.0f)};
  std::size_t wall_count = 0;
  b2Body* robot = nullptr;  // owned by `world`
  bool last_contact = false;

  bool robotTouching() const {
    for (const b2ContactEdge* e = robot->GetContactList(); e != nullptr; e = e->next) {
      if (e->contact->IsTouching()) return true;
    }
    return false;
  }
};

PhysicsWorld::PhysicsWorld(const WorldConfig& world, const RobotConfig& robot)
    : impl_(std::make_unique<Impl>()) {
  for (const WallConfig& wall : world.walls) {
    const Vec2 d = wall.to - wall.from;
    const Vec2 c = 0.5 * (wall.from + wall.to);
    b2BodyDef def;
    def.type = b2_staticBody;
    b2Body* body = impl_->world.CreateBody(&def);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(std::max(0.5 * d.norm(), kMinHalfExtentM)),
                 static_cast<float>(std::max(0.5 * wall.thickness_m, kMinHalfExtentM)),
                 toB2(c.x(), c.y()), static_cast<float>(std::atan2(d.y(), d.x())));
    b2FixtureDef fixture;
    fixture.shape = &box;
    fixture.friction = 0.0f;
    fixture.restitution = 0.0f;
    fixture.userData.pointer = static_cast<std::uintptr_t>(impl_->wall_count + 1);
    body->CreateFixture(&fixture);
    ++impl_->wall_count;
  }

  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.position = toB2(robot.start.x, robot.start.y);
  def.angle = static_cast<float>(robot.start.theta);
  // Velocities are commanded every step; a sleeping body would only add a state to reason about.
  def.allowSleep = false;
  impl_->robot = impl_->world.CreateBody(&def);
  b2CircleShape circle;
  circle.m_radius = static_cast<float>(robot.radius_m);
  b2FixtureDef fixture;
  fixture.shape = &circle;
  fixture.density = 1.0f;
  // No friction: a wall's friction would put a torque on the circle and spin it against the
  // drive's command, which a driven robot does not do.
  fixture.friction = 0.0f;
  fixture.restitution = 0.0f;
  impl_->robot->CreateFixture(&fixture);
}

PhysicsWorld::~PhysicsWorld() = default;

bool PhysicsWorld::lastStepHadContact() const { return impl_->last_contact; }

std::size_t PhysicsWorld::wallCount() const { return impl_->wall_count; }

void PhysicsWorld::wallsCrossed(const Vec2& a, const Vec2& b, std::vector<std::size_t>* walls) const {
  ROLAB_ASSERT(walls != nullptr, "walls must not be null");
  walls->clear();
  if (impl_->wall_count == 0 || (b - a).norm() < kMinRayLengthM) return;
  WallCollector collector(walls);
  impl_->world.RayCast(&collector, toB2(a.x(), a.y()), toB2(b.x(), b.y()));
  // Box2D reports fixtures in tree order; sorted, the result does not depend on its internals.
  std::sort(walls->begin(), walls->end());
}

Pose2 PhysicsWorld::step(const Pose2& world_T_robot, const DriveCommand& cmd, double dt_s) {
  ROLAB_ASSERT(dt_s > 0.0, "dt_s must be positive");
  b2Body* body = impl_->robot;
  const double c = std::cos(world_T_robot.theta), s = std::sin(world_T_robot.theta);
  // The body restarts from the caller's (double) pose each step so that the float body and the
  // double truth never drift apart.
  body->SetTransform(toB2(world_T_robot.x, world_T_robot.y),
                     static_cast<float>(world_T_robot.theta));
  // The robot drives a constant-curvature arc over the step (speed v and turn rate ω held), as
  // real wheels do and as the estimators' motion model (estimator/motion_model.h) assumes: its end
  // point is the chord of length v·dt·sinc(ω·dt/2) along the mid-step heading θ + ω·dt/2. Box2D
  // moves the body along that chord (its velocity is constant within a world step). Moving along
  // the start heading and then turning, as this did before, left a systematic 1/2·d·dθ sideways
  // error per turning step that no filter models (6 mm a step at 1 m/s and 1.2 rad/s, dt 0.1 s:
  // three times the α-model's σ_d), and made filters inconsistent on every turn.
  const double turn = cmd.omega_radps * dt_s;
  const double chord_per_arc = chordPerArc(turn);
  const double mid = world_T_robot.theta + 0.5 * turn;
  const double cm = turn == 0.0 ? c : std::cos(mid), sm = turn == 0.0 ? s : std::sin(mid);
  const b2Vec2 velocity = toB2(cmd.v_mps * chord_per_arc * cm, cmd.v_mps * chord_per_arc * sm);
  const auto omega = static_cast<float>(cmd.omega_radps);
  // A step Box2D takes whole is one world step, as it always was (so every slower run is unchanged
  // bit for bit); a faster one is split so that no world step is slowed down. The velocity keeps
  // the chord's direction in every sub-step: the sub-steps add up to the same chord and turn as
  // one step, and the robot pushes on after a contact as a driven robot does.
  std::size_t substeps = 1;
  if (!withinOneWorldStep(static_cast<float>(dt_s), velocity, omega)) {
    const double n = physicsSubsteps(cmd.v_mps, cmd.omega_radps, dt_s);
    ROLAB_ASSERT(n < 1e9, "a step needs too many physics sub-steps (the scenario loader's limits prevent this)");
    substeps = std::max<std::size_t>(2, static_cast<std::size_t>(n));
    while (!withinOneWorldStep(static_cast<float>(dt_s / static_cast<double>(substeps)), velocity, omega)) ++substeps;
  }
  const auto h = static_cast<float>(dt_s / static_cast<double>(substeps));
  for (std::size_t k = 0; k < substeps; ++k) {
    body->SetLinearVelocity(velocity);
    body->SetAngularVelocity(omega);
    impl_->world.Step(h, kVelocityIterations, kPositionIterations);
  }

  // Box2D integrates position then angle with the velocities above (symplectic Euler); this is
  // the same step in double. Using it while nothing touches the robot keeps the truth free of
  // float quantization (~1e-6 m at 10 m from the origin), so that noise-free odometry integrates
  // to the truth exactly instead of accumulating rounding as fake sideways slip.
  const Pose2 exact(world_T_robot.x + cmd.v_mps * dt_s * chord_per_arc * cm,
                    world_T_robot.y + cmd.v_mps * dt_s * chord_per_arc * sm, world_T_robot.theta + turn);
  const b2Vec2 p = body->GetPosition();
  const double angle = body->GetAngle();
  // Each sub-step rounds the float position once more; the float angle's rounding grows the same way.
  const double rounding = static_cast<double>(substeps);
  const double tol_m =
      kFreeMotionTolM + 8.0 * rounding * FLT_EPSILON * (std::abs(exact.x) + std::abs(exact.y));
  const double tol_rad =
      kFreeMotionTolRad + (rounding - 1.0) * 4.0 * FLT_EPSILON * (std::abs(world_T_robot.theta) + std::abs(cmd.omega_radps * dt_s));
  const bool deflected = std::hypot(p.x - exact.x, p.y - exact.y) > tol_m ||
                         std::abs(wrapAngle(angle - exact.theta)) > tol_rad;
  impl_->last_contact = deflected || impl_->robotTouching();
  if (!impl_->last_contact) return exact;
  return {p.x, p.y, angle};
}

}  // namespace rolab::sim
