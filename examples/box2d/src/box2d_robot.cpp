// SPDX-License-Identifier: MIT
#include <poise_sim/box2d_robot.hpp>

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace poise_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Collision categories: only the ground collides with the robot; the robot never collides
// with itself.
constexpr std::uint16_t kCatGround = 0x0001;
constexpr std::uint16_t kCatFoot = 0x0002;
constexpr std::uint16_t kCatLeg = 0x0004;
constexpr std::uint16_t kCatBody = 0x0008;

// Fixture tags (b2FixtureUserData::pointer): 1 + Part index for the robot, kTagGround for
// the ground.
constexpr std::uintptr_t kTagGround = 100;
std::uintptr_t tag_of(Box2DRobot::Part p) { return 1u + static_cast<std::uintptr_t>(p); }
std::uintptr_t tag(b2Fixture* f) { return f->GetUserData().pointer; }  // non-const in 2.4.1

// theta_i = offset_i + sign_i q_i, Box2D torque pair T_i = sign_i tau_i (see the header).
constexpr std::array<double, 4> kSign = {-1.0, 1.0, -1.0, 1.0};
constexpr std::array<double, 4> kOffset = {0.0, kPi / 2, kPi / 2, 0.0};

// Contact rest gap: Box2D keeps polygon cores 2 * b2_polygonRadius - b2_linearSlop apart
// (the contact solver corrects only penetration beyond the slop). The ground top is placed
// that far below the soles so the build pose is already the resting pose.
constexpr float kRestGap = 2.0f * b2_polygonRadius - b2_linearSlop;

}  // namespace

struct Box2DRobot::Impl : public b2ContactListener {
  std::unique_ptr<b2World> world;
  b2Body* ground = nullptr;
  std::array<b2Body*, 5> bodies{};
  std::array<b2RevoluteJoint*, 4> joints{};
  std::array<double, 5> mass{};     // [kg]
  std::array<double, 5> inertia{};  // [kg m^2] about each body's CoM, armature included

  // Per-step accumulators filled by PostSolve (Box2D units: impulses).
  std::array<double, 4> corner_impulse{};
  std::array<double, 2> lateral_impulse{};
  std::array<int, 2> points{};

  void clear_accumulators() {
    corner_impulse.fill(0.0);
    lateral_impulse.fill(0.0);
    points.fill(0);
  }

  // Total velocity-solver impulse of each contact in the step. The ground's force on a foot
  // is +P when the foot is fixture B (the manifold normal points from A to B) and -P when it
  // is fixture A. Corners are told apart by the foot-local x of each manifold point.
  void PostSolve(b2Contact* contact, const b2ContactImpulse* impulse) override {
    b2Fixture* fa = contact->GetFixtureA();
    b2Fixture* fb = contact->GetFixtureB();
    const std::uintptr_t ta = tag(fa);
    const std::uintptr_t tb = tag(fb);
    const std::uintptr_t right = tag_of(Part::right_foot);
    const std::uintptr_t left = tag_of(Part::left_foot);
    b2Fixture* foot = nullptr;
    float sign = 1.0f;
    if (ta == kTagGround && (tb == right || tb == left)) {
      foot = fb;
    } else if (tb == kTagGround && (ta == right || ta == left)) {
      foot = fa;
      sign = -1.0f;
    } else {
      return;
    }
    const int side = tag(foot) == right ? 0 : 1;
    const b2Body* foot_body = foot->GetBody();
    b2WorldManifold wm;
    contact->GetWorldManifold(&wm);
    const b2Vec2 n = wm.normal;
    const b2Vec2 t = b2Cross(n, 1.0f);
    const int count = std::min(impulse->count, contact->GetManifold()->pointCount);
    for (int j = 0; j < count; ++j) {
      const b2Vec2 p = sign * (impulse->normalImpulses[j] * n + impulse->tangentImpulses[j] * t);
      const float local_x = foot_body->GetLocalPoint(wm.points[j]).x;
      const int corner = 2 * side + (local_x > 0.0f ? 1 : 0);
      corner_impulse[static_cast<std::size_t>(corner)] += p.y;
      lateral_impulse[static_cast<std::size_t>(side)] += p.x;
      ++points[static_cast<std::size_t>(side)];
    }
  }
};

std::unique_ptr<Box2DRobot> Box2DRobot::create(const RobotParams& params, const SimConfig& config,
                                               std::string* error) {
  return make_or_report<Box2DRobot>(params, config, error);
}

Box2DRobot::Box2DRobot(const RobotParams& params, const SimConfig& config)
    : Plant(params, config, "Box2D"), impl_(std::make_unique<Impl>()) {
  const double S = config.box2d.scale;
  const double g = config.gravity;
  Impl& im = *impl_;
  im.world = std::make_unique<b2World>(b2Vec2(0.0f, static_cast<float>(-g * S)));
  im.world->SetAllowSleeping(false);     // sleeping bodies get no PostSolve
  im.world->SetContinuousPhysics(false); // TOI sub-steps would call PostSolve again
  im.world->SetContactListener(impl_.get());
  apply_gravity(config.initial_slope);

  auto f = [](double v) { return static_cast<float>(v); };

  if (config.with_ground) {
    const double half_thickness = 0.5;  // [m]
    b2BodyDef bd;
    bd.type = b2_staticBody;
    bd.position.Set(0.0f, -kRestGap - f(half_thickness * S));
    im.ground = im.world->CreateBody(&bd);
    b2PolygonShape box;
    box.SetAsBox(f(config.ground_half_length * S), f(half_thickness * S));
    b2FixtureDef fd;
    fd.shape = &box;
    fd.density = 0.0f;
    fd.friction = f(params.friction);  // mixed friction sqrt(mu * mu) = mu
    fd.restitution = 0.0f;
    fd.filter.categoryBits = kCatGround;
    fd.filter.maskBits = kCatFoot | kCatLeg | kCatBody;
    fd.userData.pointer = kTagGround;
    im.ground->CreateFixture(&fd);
  }

  const double M = params.effective_body_mass();
  const double m = params.effective_leg_mass();
  const double mf = params.effective_foot_mass();
  const double L = params.leg_length;
  const double lc = params.leg_com;
  const double lB = params.half_hip_width;
  const double hb = params.body_height;
  const double lf = params.half_foot_width;
  const double hf = params.foot_height;
  const double xf = params.half_stance;
  const double lift = config.initial_lift;
  const double arm = params.armature;

  // Body poses from the closed-chain build pose (Plant::build_pose).
  const BuildPose& pose = build_pose();
  const double a_leg_r = pose.leg_angle_right;
  const double a_leg_l = pose.leg_angle_left;
  const double a_body = pose.body_angle;
  const double hip_mid_x = pose.hip_mid_x;
  const double hip_mid_y = pose.hip_mid_y;

  // Create one dynamic body with a box fixture and explicit mass data (SI inputs).
  auto make_body = [&](Part part, double x, double y, double angle, double box_hx,
                       double box_hy, double box_cx, double box_cy, std::uint16_t category,
                       double mass, double com_x, double com_y, double inertia_com) {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position.Set(f(x * S), f((y + lift) * S));
    bd.angle = f(angle);
    b2Body* b = im.world->CreateBody(&bd);
    b2PolygonShape box;
    box.SetAsBox(f(box_hx * S), f(box_hy * S), b2Vec2(f(box_cx * S), f(box_cy * S)), 0.0f);
    b2FixtureDef fd;
    fd.shape = &box;
    fd.density = f(mass / (4.0 * box_hx * box_hy * S * S));  // overridden by SetMassData below
    fd.friction = f(params.friction);
    fd.restitution = 0.0f;
    fd.filter.categoryBits = category;
    fd.filter.maskBits = kCatGround;
    fd.userData.pointer = tag_of(part);
    b->CreateFixture(&fd);
    b2MassData md;
    md.mass = f(mass);
    md.center.Set(f(com_x * S), f(com_y * S));
    // b2MassData::I is about the body origin.
    md.I = f((inertia_com + mass * (com_x * com_x + com_y * com_y)) * S * S);
    b->SetMassData(&md);
    const auto k = static_cast<std::size_t>(part);
    im.bodies[k] = b;
    im.mass[k] = mass;
    im.inertia[k] = inertia_com;
    return b;
  };

  const double foot_inertia = mf * (4.0 * lf * lf + hf * hf) / 12.0 + arm;
  const double leg_inertia = m * L * L / 12.0 + arm;
  const double body_inertia = M * (4.0 * lB * lB + hb * hb) / 12.0;
  // Leg collision box: from 15 % of L above the ankle to the hip, 6 % of L wide, so that it
  // clears the ground in any upright posture (it only serves fall detection).
  const double leg_y0 = 0.15 * L;
  const double leg_hw = 0.03 * L;
  const double leg_hy = 0.5 * (L - leg_y0);
  const double leg_cy = leg_y0 + leg_hy;

  make_body(Part::right_foot, -xf, 0.0, 0.0, lf, 0.5 * hf, 0.0, 0.5 * hf, kCatFoot, mf, 0.0,
            0.5 * hf, foot_inertia);
  make_body(Part::left_foot, xf, 0.0, 0.0, lf, 0.5 * hf, 0.0, 0.5 * hf, kCatFoot, mf, 0.0,
            0.5 * hf, foot_inertia);
  make_body(Part::right_leg, -xf, 0.0, a_leg_r, leg_hw, leg_hy, 0.0, leg_cy, kCatLeg, m, 0.0,
            lc, leg_inertia);
  make_body(Part::left_leg, xf, 0.0, a_leg_l, leg_hw, leg_hy, 0.0, leg_cy, kCatLeg, m, 0.0, lc,
            leg_inertia);
  make_body(Part::body, hip_mid_x, hip_mid_y, a_body, lB, 0.5 * hb, 0.0, 0.0, kCatBody, M, 0.0,
            0.0, body_inertia);

  auto make_joint = [&](Part a, Part b, double ax, double ay, double bx, double by) {
    b2RevoluteJointDef jd;
    jd.bodyA = im.bodies[static_cast<std::size_t>(a)];
    jd.bodyB = im.bodies[static_cast<std::size_t>(b)];
    jd.localAnchorA.Set(f(ax * S), f(ay * S));
    jd.localAnchorB.Set(f(bx * S), f(by * S));
    jd.referenceAngle = 0.0f;  // joint angle = angle_B - angle_A
    jd.collideConnected = false;
    return static_cast<b2RevoluteJoint*>(im.world->CreateJoint(&jd));
  };
  im.joints[poise::right_ankle] = make_joint(Part::right_foot, Part::right_leg, 0, 0, 0, 0);
  im.joints[poise::right_hip] = make_joint(Part::right_leg, Part::body, 0, L, -lB, 0);
  im.joints[poise::left_hip] = make_joint(Part::left_leg, Part::body, 0, L, lB, 0);
  im.joints[poise::left_ankle] = make_joint(Part::left_foot, Part::left_leg, 0, 0, 0, 0);

  im.clear_accumulators();
  read_sensors();
}

Box2DRobot::~Box2DRobot() = default;

void Box2DRobot::apply_gravity(double alpha) {
  const double gs = config().gravity * config().box2d.scale;
  impl_->world->SetGravity(
      b2Vec2(static_cast<float>(-gs * std::sin(alpha)), static_cast<float>(-gs * std::cos(alpha))));
}

void Box2DRobot::apply_lateral_impulse(double impulse) {
  b2Body* b = impl_->bodies[static_cast<std::size_t>(Part::body)];
  b->ApplyLinearImpulseToCenter(b2Vec2(static_cast<float>(impulse * config().box2d.scale), 0.0f), true);
}

void Box2DRobot::advance(const std::array<double, 4>& tau) {
  Impl& im = *impl_;
  const double S2 = config().box2d.scale * config().box2d.scale;
  for (std::size_t i = 0; i < 4; ++i) {
    const float T = static_cast<float>(kSign[i] * tau[i] * S2);
    b2RevoluteJoint* j = im.joints[i];
    j->GetBodyB()->ApplyTorque(T, true);
    j->GetBodyA()->ApplyTorque(-T, true);
  }
  im.clear_accumulators();
  im.world->Step(static_cast<float>(config().dt), config().box2d.velocity_iterations,
                 config().box2d.position_iterations);
  read_sensors();
}

void Box2DRobot::read_sensors() {
  Impl& im = *impl_;
  const double S = config().box2d.scale;
  Sensors& s = sensors_;
  for (std::size_t i = 0; i < 4; ++i) {
    const b2RevoluteJoint* j = im.joints[i];
    s.theta[i] = kOffset[i] + kSign[i] * static_cast<double>(j->GetJointAngle());
    s.theta_dot[i] = kSign[i] * static_cast<double>(j->GetJointSpeed());
  }
  const double force_scale = 1.0 / (config().dt * S);
  for (std::size_t c = 0; c < 4; ++c) s.force[c] = im.corner_impulse[c] * force_scale;

  GroundTruth& g = s.truth;
  g.slope = slope();
  double mt = 0.0, cx = 0.0, cy = 0.0, vx = 0.0, vy = 0.0, ke = 0.0;
  for (std::size_t k = 0; k < 5; ++k) {
    const b2Body* b = im.bodies[k];
    const b2Vec2 p = b->GetWorldCenter();
    const b2Vec2 v = b->GetLinearVelocity();
    const double m = im.mass[k];
    const double px = p.x / S, py = p.y / S, ux = v.x / S, uy = v.y / S;
    const double w = b->GetAngularVelocity();
    mt += m;
    cx += m * px;
    cy += m * py;
    vx += m * ux;
    vy += m * uy;
    ke += 0.5 * m * (ux * ux + uy * uy) + 0.5 * im.inertia[k] * w * w;
  }
  g.com_x = cx / mt;
  g.com_y = cy / mt;
  g.com_vx = vx / mt;
  g.com_vy = vy / mt;
  g.kinetic_energy = ke;
  const b2Body* body = im.bodies[static_cast<std::size_t>(Part::body)];
  g.body_tilt = body->GetAngle();
  g.hip_mid_x = body->GetPosition().x / S;
  g.hip_mid_y = body->GetPosition().y / S;
  const std::array<Part, 2> feet = {Part::right_foot, Part::left_foot};
  for (std::size_t k = 0; k < 2; ++k) {
    const b2Body* foot = im.bodies[static_cast<std::size_t>(feet[k])];
    g.ankle_x[k] = foot->GetPosition().x / S;
    g.ankle_y[k] = foot->GetPosition().y / S;
    g.foot_angle[k] = foot->GetAngle();
    g.foot_lateral_force[k] = im.lateral_impulse[k] * force_scale;
    g.contact_points[k] = im.points[k];
  }
  g.body_on_ground = g.right_leg_on_ground = g.left_leg_on_ground = false;
  for (b2Contact* c = im.world->GetContactList(); c != nullptr; c = c->GetNext()) {
    if (!c->IsTouching()) continue;
    const std::uintptr_t ta = tag(c->GetFixtureA());
    const std::uintptr_t tb = tag(c->GetFixtureB());
    if (ta != kTagGround && tb != kTagGround) continue;
    const std::uintptr_t other = ta == kTagGround ? tb : ta;
    if (other == tag_of(Part::body)) g.body_on_ground = true;
    if (other == tag_of(Part::right_leg)) g.right_leg_on_ground = true;
    if (other == tag_of(Part::left_leg)) g.left_leg_on_ground = true;
  }
}

b2World& Box2DRobot::world() noexcept { return *impl_->world; }
b2Body* Box2DRobot::body(Part part) noexcept {
  return impl_->bodies[static_cast<std::size_t>(part)];
}
b2RevoluteJoint* Box2DRobot::joint(int index) noexcept {
  return index >= 0 && index < 4 ? impl_->joints[static_cast<std::size_t>(index)] : nullptr;
}

}  // namespace poise_sim
