#include "common/msg/pose.hpp"
#include "sim_stub/simulator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "sim_stub/mjcf.hpp"

namespace quadpips::sim {

namespace {

constexpr std::array<const char*, msg::kLegs> kLegNames = {"LF", "RF", "LH", "RH"};
constexpr double kGravity = 9.81;
constexpr double kDropClearance = 0.005;  // m the feet start above the terrain before settling

bool finite(const msg::Joints& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); });
}

void fnv(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 0x100000001B3ull;
  }
}

}  // namespace

Simulator::Simulator(robot::RobotDescription robot, World world, const SimOptions& opt)
    : robot_(std::move(robot)), world_(std::move(world)), opt_(opt) {
  if (!(opt.physics_dt > 0.0) || !(opt.control_dt >= opt.physics_dt)) {
    throw std::invalid_argument("sim: physics_dt must be positive and at most control_dt");
  }
  const double ratio = opt.control_dt / opt.physics_dt;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (std::abs(ratio - substeps_) > 1e-9) throw std::invalid_argument("sim: physics_dt must divide control_dt");
  control_ns_ = from_seconds(opt.control_dt);
  compile(opt);
  compute_standing();
  reset(opt.seed);
}

std::unique_ptr<Simulator> Simulator::from_files(const std::string& robot_yaml, const std::string& world_yaml,
                                                 const SimOptions& opt) {
  return std::make_unique<Simulator>(robot::load_robot(robot_yaml), load_world(world_yaml), opt);
}

Simulator::~Simulator() {
  camera_.reset();
  terrain_.reset();
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void Simulator::compile(const SimOptions& opt) {
  MjcfOptions mo;
  mo.timestep = opt.physics_dt;
  mo.foot_friction = opt.foot_friction >= 0.0 ? opt.foot_friction : robot_.foot_friction;
  mo.impratio = opt.impratio;
  const std::string xml = build_mjcf(robot_, world_, mo);

  auto vfs = std::make_unique_for_overwrite<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* fname = "quadpips_sim.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), fname, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("sim: cannot create the MuJoCo virtual file");
  }
  const int idx = mj_findFileVFS(vfs.get(), fname);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = "";
  m_ = mj_loadXML(fname, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!m_) {
    throw std::runtime_error("sim: MuJoCo rejected the model of " + robot_.urdf_path + " on " + world_.file +
                             ": " + err);
  }
  d_ = mj_makeData(m_);
  mj_forward(m_, d_);

  for (std::size_t i = 0; i < msg::kJoints; ++i) {
    const int j = mj_name2id(m_, mjOBJ_JOINT, robot_.joint_names[i].c_str());
    const int a = mj_name2id(m_, mjOBJ_ACTUATOR, robot_.joint_names[i].c_str());
    if (j < 0 || a != static_cast<int>(i)) throw std::runtime_error("sim: joint/actuator order broken");
    qadr_[i] = m_->jnt_qposadr[j];
    vadr_[i] = m_->jnt_dofadr[j];
  }
  base_body_ = mj_name2id(m_, mjOBJ_BODY, robot_.base_link.c_str());
  const auto ngeom = static_cast<std::size_t>(m_->ngeom);
  geom_terrain_.assign(ngeom, -1);
  geom_leg_.assign(ngeom, -1);
  geom_base_.assign(ngeom, 0);
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    foot_body_[leg] = mj_name2id(m_, mjOBJ_BODY, robot_.foot_links[leg].c_str());
    foot_geom_[leg] = -1;
  }
  for (std::size_t g = 0; g < ngeom; ++g) {
    const int body = m_->geom_bodyid[g];
    if (body == base_body_) geom_base_[g] = 1;
    for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
      if (body == foot_body_[leg]) {
        geom_leg_[g] = static_cast<int>(leg);
        if (foot_geom_[leg] < 0) foot_geom_[leg] = static_cast<int>(g);
      }
    }
  }
  terrain_ = std::make_unique<TerrainScene>(m_, world_);
  for (std::size_t t = 0; t < terrain_->geoms().size(); ++t) {
    geom_terrain_[static_cast<std::size_t>(terrain_->geoms()[t].mj_id)] = static_cast<int>(t);
  }

  const robot::CameraMount& c = robot_.camera;
  if (c.width > msg::kDepthMaxWidth || c.height > msg::kDepthMaxHeight) {
    throw std::runtime_error("sim: camera " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                             " exceeds the DepthImage capacity");
  }
  base_T_camera_ = c.base_T_camera();
  CameraIntrinsics k;
  k.width = c.width;
  k.height = c.height;
  k.fx = c.fx;
  k.fy = c.fy;
  k.cx = c.cx;
  k.cy = c.cy;
  k.min_range = c.min_range;
  k.max_range = c.max_range;
  DepthNoise dn = opt.depth;
  dn.enabled = dn.enabled && opt.noise;
  camera_ = std::make_unique<DepthCamera>(*terrain_, k, dn, opt.seed);
}

void Simulator::compute_standing() {
  // Static equilibrium at the nominal stance, base level at its nominal height:
  //   qfrc_bias = tau + J^T f  (MuJoCo's equation of motion with qacc = 0, qvel = 0),
  // with the 12 foot forces f of least norm that balance the base rows, then tau from the joint rows.
  mjData* d = d_;  // reset() overwrites it afterwards
  mj_resetData(m_, d);
  d->qpos[2] = robot_.nominal_base_height;
  for (std::size_t i = 0; i < msg::kJoints; ++i) d->qpos[qadr_[i]] = robot_.nominal_joints[i];
  mj_forward(m_, d);
  const auto nv = static_cast<std::size_t>(m_->nv);
  Eigen::MatrixXd J(3 * msg::kLegs, nv);
  std::vector<mjtNum> jacp(3 * nv);
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const auto b = static_cast<std::size_t>(foot_body_[leg]);
    mjtNum point[3] = {d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2] - robot_.foot_radius};
    mj_jac(m_, d, jacp.data(), nullptr, point, foot_body_[leg]);
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t k = 0; k < nv; ++k) J(static_cast<Eigen::Index>(3 * leg + r), static_cast<Eigen::Index>(k)) = jacp[r * nv + k];
    }
  }
  Eigen::VectorXd bias(static_cast<Eigen::Index>(nv));
  for (std::size_t k = 0; k < nv; ++k) bias(static_cast<Eigen::Index>(k)) = d->qfrc_bias[k];
  const Eigen::MatrixXd A = J.leftCols(6).transpose();  // 6 x 12
  const Eigen::VectorXd f = A.transpose() * (A * A.transpose()).ldlt().solve(bias.head(6));
  const Eigen::VectorXd jtf = J.transpose() * f;

  standing_ = msg::JointCommand{};
  standing_.mode = msg::CommandMode::kActive;
  for (std::size_t i = 0; i < msg::kJoints; ++i) {
    const auto v = static_cast<Eigen::Index>(vadr_[i]);
    standing_.q[i] = robot_.nominal_joints[i];
    standing_.kp[i] = robot_.kp[i % robot::kJointsPerLeg];
    standing_.kd[i] = robot_.kd[i % robot::kJointsPerLeg];
    standing_.tau_ff[i] = std::clamp(bias(v) - jtf(v), -robot_.limits[i].tau_max, robot_.limits[i].tau_max);
  }
}

void Simulator::reset(std::uint64_t seed) {
  begin_trial(seed);

  // Place the feet (at the nominal stance) just above the highest terrain under any of them.
  const Eigen::Matrix3d Ryaw = Eigen::AngleAxisd(start_yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto feet = robot_.foot_positions(robot_.nominal_joints);
  double z = -std::numeric_limits<double>::infinity();
  for (const auto& f : feet) {
    const Eigen::Vector3d w = Ryaw * f + Eigen::Vector3d(start_x_, start_y_, 0.0);
    z = std::max(z, terrain_->height_at(w.x(), w.y()) + robot_.foot_radius - f.z());
  }
  mj_resetData(m_, d_);
  d_->qpos[0] = start_x_;
  d_->qpos[1] = start_y_;
  d_->qpos[2] = z + kDropClearance;
  d_->qpos[3] = std::cos(start_yaw_ / 2);
  d_->qpos[6] = std::sin(start_yaw_ / 2);
  for (std::size_t i = 0; i < msg::kJoints; ++i) d_->qpos[qadr_[i]] = robot_.nominal_joints[i];
  settle(standing_);
  judge_armed_ = true;
  arm_judge_now();
}

void Simulator::reset_to_joints(std::uint64_t seed, const msg::Joints& q) {
  begin_trial(seed);
  mj_resetData(m_, d_);
  d_->qpos[0] = start_x_;
  d_->qpos[1] = start_y_;
  d_->qpos[3] = std::cos(start_yaw_ / 2);
  d_->qpos[6] = std::sin(start_yaw_ / 2);
  for (std::size_t i = 0; i < msg::kJoints; ++i) d_->qpos[qadr_[i]] = q[i];
  // Drop height: every robot collision geom's bounding sphere clear of the terrain under it.
  d_->qpos[2] = 0.0;
  mj_kinematics(m_, d_);
  double lift = -std::numeric_limits<double>::infinity();
  for (std::size_t g = 0; g < geom_terrain_.size(); ++g) {
    if (geom_terrain_[g] >= 0 || m_->geom_bodyid[g] == 0) continue;
    const mjtNum* p = d_->geom_xpos + 3 * g;
    lift = std::max(lift, terrain_->height_at(p[0], p[1]) + m_->geom_rbound[g] - p[2]);
  }
  d_->qpos[2] = lift + kDropClearance;
  msg::JointCommand hold{};
  hold.mode = msg::CommandMode::kActive;
  for (std::size_t i = 0; i < msg::kJoints; ++i) {
    hold.q[i] = q[i];
    hold.kp[i] = robot_.kp[i % robot::kJointsPerLeg];
    hold.kd[i] = robot_.kd[i % robot::kJointsPerLeg];
  }
  settle(hold);
  judge_armed_ = false;
}

void Simulator::arm_judge() {
  if (judge_armed_) return;
  judge_armed_ = true;
  arm_judge_now();
}

void Simulator::arm_judge_now() {
  judge_.reset(start_x_, start_y_, world_.goal.x, world_.goal.y, world_.goal.radius, world_.time_limit,
               robot_.nominal_base_height, opt_.judge);
  judge_tick();
}

void Simulator::apply_base_velocity_change(const Eigen::Vector3d& dv, const Eigen::Vector3d& dw) {
  for (int k = 0; k < 3; ++k) {
    d_->qvel[k] += dv(k);
    d_->qvel[3 + k] += dw(k);
  }
  step1_done_ = false;  // velocity-dependent terms of the pending mj_step1 are stale now
}

void Simulator::settle(const msg::JointCommand& cmd) {
  step1_done_ = false;
  cmd_ = cmd;
  applied_.fill(0.0);
  foot_force_.fill(0.0);
  const auto n = static_cast<int>(std::lround(opt_.settle_time / opt_.physics_dt));
  physics_steps(n);
  d_->time = 0.0;
  time_ = 0;
  seq_ = 0;
}

void Simulator::begin_trial(std::uint64_t seed) {
  seed_ = seed;
  Rng trial(seed, kStreamTrial);
  enc_rng_ = Rng(seed, kStreamEncoders);
  imu_rng_ = Rng(seed, kStreamImu);
  camera_->reseed(seed);
  const ImuNoise& in = opt_.imu;
  const double gb = opt_.noise ? in.gyro_bias : 0.0, ab = opt_.noise ? in.accel_bias : 0.0,
               ob = opt_.noise ? in.orientation_bias : 0.0;
  for (Eigen::Index k = 0; k < 3; ++k) {
    gyro_bias_(k) = imu_rng_.uniform(-gb, gb);
    accel_bias_(k) = imu_rng_.uniform(-ab, ab);
    orient_bias_(k) = imu_rng_.uniform(-ob, ob);
  }

  start_x_ = world_.start.x + trial.uniform(-world_.trial.start_xy, world_.trial.start_xy);
  start_y_ = world_.start.y + trial.uniform(-world_.trial.start_xy, world_.trial.start_xy);
  start_yaw_ = world_.start.yaw + trial.uniform(-world_.trial.start_yaw, world_.trial.start_yaw);
}

bool Simulator::set_command(const msg::JointCommand& cmd) {
  if (!finite(cmd.q) || !finite(cmd.dq) || !finite(cmd.kp) || !finite(cmd.kd) || !finite(cmd.tau_ff)) return false;
  cmd_ = cmd;
  return true;
}

void Simulator::apply_command() {
  for (std::size_t i = 0; i < msg::kJoints; ++i) {
    const double q = d_->qpos[qadr_[i]], dq = d_->qvel[vadr_[i]];
    double tau = 0.0;
    switch (cmd_.mode) {
      case msg::CommandMode::kActive:
        tau = cmd_.tau_ff[i] + cmd_.kp[i] * (cmd_.q[i] - q) + cmd_.kd[i] * (cmd_.dq[i] - dq);
        break;
      case msg::CommandMode::kDamp: {
        const double kd = cmd_.kd[i] > 0.0 ? cmd_.kd[i] : robot_.kd[i % robot::kJointsPerLeg];
        tau = -kd * dq;
        break;
      }
      case msg::CommandMode::kPassive: break;
    }
    const double lim = robot_.limits[i].tau_max;
    tau = std::clamp(tau, -lim, lim);
    d_->ctrl[i] = tau;
    applied_[i] = tau;
  }
}

void Simulator::physics_steps(int n) {
  // mj_step1 / mj_step2 so that kinematics and contacts are current at the end of each call
  // (mj_step leaves them one step behind the integrated state); same cost as mj_step.
  for (int s = 0; s < n; ++s) {
    if (!step1_done_) mj_step1(m_, d_);
    apply_command();
    mj_step2(m_, d_);
    step1_done_ = false;
  }
  // Foot normal forces from the contacts of the last step (consistent with its efc_force).
  foot_force_.fill(0.0);
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    for (const int g : {con.geom1, con.geom2}) {
      const int leg = geom_leg_[static_cast<std::size_t>(g)];
      if (leg < 0) continue;
      mjtNum f[6];
      mj_contactForce(m_, d_, c, f);
      foot_force_[static_cast<std::size_t>(leg)] += f[0];
    }
  }
  mj_step1(m_, d_);
  step1_done_ = true;
}

void Simulator::step() {
  physics_steps(substeps_);
  time_ += control_ns_;
  if (judge_armed_) judge_tick();
}

void Simulator::judge_tick() {
  TrialJudge::Tick k;
  k.t = time_;
  k.x = d_->qpos[0];
  k.y = d_->qpos[1];
  const math::Quat q(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
  const math::Vec3 rpy = math::rpy_from_quat(q.normalized());
  k.roll = rpy.x();
  k.pitch = rpy.y();
  k.height_above_terrain = d_->qpos[2] - terrain_->height_at(k.x, k.y);
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    const auto g1 = static_cast<std::size_t>(con.geom1), g2 = static_cast<std::size_t>(con.geom2);
    const int t = geom_terrain_[g1] >= 0 ? geom_terrain_[g1] : geom_terrain_[g2];
    const int robot_geom = geom_terrain_[g1] >= 0 ? con.geom2 : con.geom1;
    if (t < 0 || geom_terrain_[static_cast<std::size_t>(robot_geom)] >= 0) continue;
    if (terrain_->geoms()[static_cast<std::size_t>(t)].role == Role::kHazard && k.hazard_terrain < 0) {
      k.hazard_terrain = t;
      k.hazard_robot_geom = robot_geom;
    }
    if (geom_base_[static_cast<std::size_t>(robot_geom)] && k.base_terrain < 0) k.base_terrain = t;
  }
  judge_.update(k, [this](int terrain, int robot_geom) {
    const std::string name = terrain_name(terrain);
    const char* role = role_name(terrain_->geoms()[static_cast<std::size_t>(terrain)].role);
    std::string who;
    if (robot_geom >= 0) {
      const int leg = geom_leg_[static_cast<std::size_t>(robot_geom)];
      if (leg >= 0) {
        who = std::string("foot ") + kLegNames[static_cast<std::size_t>(leg)];
      } else {
        const char* body = mj_id2name(m_, mjOBJ_BODY, m_->geom_bodyid[robot_geom]);
        who = std::string("link ") + (body ? body : "?");
      }
      return std::pair<std::string, std::string>(who + " touched " + role + " '" + name + "'", name);
    }
    return std::pair<std::string, std::string>(std::string(role) + " '" + name + "'", name);
  });
}

int Simulator::warnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d_->warning[i].number;
  return n;
}

std::string Simulator::terrain_name(int terrain) const {
  if (terrain <= 0) return "ground";
  return world_.geoms[terrain_->geoms()[static_cast<std::size_t>(terrain)].world_index].name;
}

math::Pose Simulator::base_pose() const {
  math::Pose p;
  p.rotation = math::Quat(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]).normalized();
  p.translation = math::Vec3(d_->qpos[0], d_->qpos[1], d_->qpos[2]);
  return p;
}

math::Pose Simulator::camera_pose() const {
  math::Pose c;
  c.rotation = math::Quat(base_T_camera_.rotation());
  c.translation = base_T_camera_.translation();
  return base_pose() * c;
}

void Simulator::read_sensors(msg::SensorSnapshot& out) {
  out.t_sample = time_;
  out.seq = ++seq_;
  const bool noisy = opt_.noise;
  const EncoderNoise& en = opt_.encoders;
  for (std::size_t i = 0; i < msg::kJoints; ++i) {
    out.q[i] = d_->qpos[qadr_[i]] + (noisy ? en.q_sigma * enc_rng_.normal() : 0.0);
    out.dq[i] = d_->qvel[vadr_[i]] + (noisy ? en.dq_sigma * enc_rng_.normal() : 0.0);
    out.tau[i] = applied_[i] + (noisy ? en.tau_sigma * enc_rng_.normal() : 0.0);
  }
  const math::Quat q = base_pose().rotation;
  const ImuNoise& in = opt_.imu;
  auto white = [&](double sigma) {
    return noisy ? Eigen::Vector3d(sigma * imu_rng_.normal(), sigma * imu_rng_.normal(), sigma * imu_rng_.normal())
                 : Eigen::Vector3d::Zero().eval();
  };
  const Eigen::Vector3d gyro = Eigen::Vector3d(d_->qvel[3], d_->qvel[4], d_->qvel[5]) + gyro_bias_ + white(in.gyro_sigma);
  // Specific force of the base origin: R^T (a - g), g = (0, 0, -9.81).
  const Eigen::Vector3d a_world(d_->qacc[0], d_->qacc[1], d_->qacc[2] + kGravity);
  const Eigen::Vector3d accel = q.conjugate() * a_world + accel_bias_ + white(in.accel_sigma);
  const Eigen::Vector3d dth = orient_bias_ + white(in.orientation_sigma);
  math::Quat qm = q;
  if (dth.norm() > 0.0) qm = (q * math::Quat(Eigen::AngleAxisd(dth.norm(), dth.normalized()))).normalized();
  out.imu.orientation = {qm.w(), qm.x(), qm.y(), qm.z()};
  out.imu.gyro = {gyro.x(), gyro.y(), gyro.z()};
  out.imu.accel = {accel.x(), accel.y(), accel.z()};
  out.foot_force = foot_force_;
  out.fault_flags = 0;
}

void Simulator::ground_truth(msg::GroundTruth& out) const {
  out.t_sample = time_;
  out.world_T_base = msg::to_data(base_pose());
  out.linear_velocity = {d_->qvel[0], d_->qvel[1], d_->qvel[2]};
  out.angular_velocity = {d_->qvel[3], d_->qvel[4], d_->qvel[5]};
  out.foot_contact.fill(false);
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    for (const int g : {con.geom1, con.geom2}) {
      const int leg = geom_leg_[static_cast<std::size_t>(g)];
      if (leg >= 0) out.foot_contact[static_cast<std::size_t>(leg)] = true;
    }
  }
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const auto b = static_cast<std::size_t>(foot_body_[leg]);
    out.foot_position[leg] = {d_->xpos[3 * b], d_->xpos[3 * b + 1], d_->xpos[3 * b + 2]};
  }
}

void Simulator::render_depth(msg::DepthImage& out, msg::LabelImage* labels) {
  camera_->render(camera_pose(), time_, out, labels);
}

std::string Simulator::trial_json() const {
  auto quoted = [](const std::string& s) {
    std::string o = "\"";
    for (const char c : s) {
      if (c == '"' || c == '\\') o += '\\';
      o += c;
    }
    return o + "\"";
  };
  char start[160];
  std::snprintf(start, sizeof start, "\"start\": [%.4f, %.4f, %.4f], \"goal\": [%.4f, %.4f, %.4f]", start_x_,
                start_y_, start_yaw_, world_.goal.x, world_.goal.y, world_.goal.radius);
  return judge_.json("\"robot\": " + quoted(robot_.name) + ", \"world\": " + quoted(world_.name) +
                     ", \"seed\": " + std::to_string(seed_) + ", " + start);
}

std::uint64_t Simulator::state_hash() const {
  std::uint64_t h = 0xCBF29CE484222325ull;
  fnv(h, &time_, sizeof time_);
  fnv(h, d_->qpos, sizeof(mjtNum) * static_cast<std::size_t>(m_->nq));
  fnv(h, d_->qvel, sizeof(mjtNum) * static_cast<std::size_t>(m_->nv));
  fnv(h, d_->qacc, sizeof(mjtNum) * static_cast<std::size_t>(m_->nv));
  fnv(h, d_->ctrl, sizeof(mjtNum) * static_cast<std::size_t>(m_->nu));
  return h;
}

}  // namespace quadpips::sim
