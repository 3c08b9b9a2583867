#include "sim_stub/mjcf.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "common/math/se3.hpp"

namespace quadpips::sim {

namespace {

// Shortest round-trip decimal: the MJCF carries every double exactly.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string quat(const Eigen::Quaterniond& q) {
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

Eigen::Quaterniond to_quat(const urdf::Rotation& r) { return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized(); }
Eigen::Vector3d to_vec(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

class Writer {
 public:
  Writer(const robot::RobotDescription& robot, const MjcfOptions& opt) : robot_(robot), opt_(opt) {}

  void body(const urdf::Link& link, std::ostringstream& o, int depth) {
    const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
    // Inertia: rotate the URDF tensor into the link frame so no inertial frame rotation is needed.
    if (link.inertial && link.inertial->mass > 0.0) {
      const auto& in = *link.inertial;
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d R = to_quat(in.origin.rotation).toRotationMatrix();
      const Eigen::Matrix3d Il = R * I * R.transpose();
      o << pad << "<inertial pos=\"" << vec(to_vec(in.origin.position)) << "\" mass=\"" << num(in.mass)
        << "\" fullinertia=\"" << num(Il(0, 0)) << " " << num(Il(1, 1)) << " " << num(Il(2, 2)) << " "
        << num(Il(0, 1)) << " " << num(Il(0, 2)) << " " << num(Il(1, 2)) << "\"/>\n";
    }
    std::vector<urdf::CollisionSharedPtr> cols = link.collision_array;
    if (cols.empty() && link.collision) cols.push_back(link.collision);
    const bool foot = std::find(robot_.foot_links.begin(), robot_.foot_links.end(), link.name) != robot_.foot_links.end();
    int k = 0;
    for (const auto& c : cols) {
      if (!c || !c->geometry) continue;
      std::string type, size;
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*c->geometry);
          type = "box";
          size = num(b.dim.x / 2) + " " + num(b.dim.y / 2) + " " + num(b.dim.z / 2);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
          type = "cylinder";
          size = num(cy.radius) + " " + num(cy.length / 2);
          break;
        }
        case urdf::Geometry::SPHERE: {
          type = "sphere";
          size = num(static_cast<const urdf::Sphere&>(*c->geometry).radius);
          break;
        }
        default:
          throw std::runtime_error(robot_.urdf_path + ": link '" + link.name +
                                   "' has a mesh collision geometry; the simulation takes box, cylinder "
                                   "and sphere collisions only");
      }
      o << pad << "<geom name=\"" << link.name << (foot ? "_foot" : "_col") << k++ << "\" type=\"" << type
        << "\" size=\"" << size << "\" pos=\"" << vec(to_vec(c->origin.position)) << "\" quat=\""
        << quat(to_quat(c->origin.rotation)) << "\" group=\"" << kRobotGroup
        << "\" contype=\"0\" conaffinity=\"1\"";
      if (foot) {
        // priority 1: the foot's friction, not the larger of the pair, governs foot contacts.
        o << " priority=\"1\" condim=\"3\" friction=\"" << num(opt_.foot_friction) << " 0.005 0.0001\"";
      }
      o << "/>\n";
    }
    for (const auto& child : link.child_links) {
      const urdf::Joint& j = *child->parent_joint;
      const auto& T = j.parent_to_joint_origin_transform;
      o << pad << "<body name=\"" << child->name << "\" pos=\"" << vec(to_vec(T.position)) << "\" quat=\""
        << quat(to_quat(T.rotation)) << "\">\n";
      if (j.type == urdf::Joint::REVOLUTE) {
        o << pad << "  <joint name=\"" << j.name << "\" type=\"hinge\" axis=\"" << vec(to_vec(j.axis).normalized())
          << "\" limited=\"true\" range=\"" << num(j.limits->lower) << " " << num(j.limits->upper)
          << "\" damping=\"" << num(robot_.joint_damping) << "\" armature=\"" << num(robot_.armature)
          << "\" frictionloss=\"" << num(robot_.joint_friction) << "\"/>\n";
      } else if (j.type != urdf::Joint::FIXED) {
        throw std::runtime_error(robot_.urdf_path + ": joint '" + j.name + "' is neither revolute nor fixed");
      }
      body(*child, o, depth + 1);
      o << pad << "</body>\n";
    }
  }

 private:
  const robot::RobotDescription& robot_;
  const MjcfOptions& opt_;
};

Eigen::Quaterniond geom_rotation(const WorldGeom& g) {
  return math::quat_from_rpy(g.rpy.x(), g.rpy.y(), g.rpy.z());
}

}  // namespace

std::string terrain_geom_name(std::size_t index) { return "terrain_" + std::to_string(index); }

std::string build_mjcf(const robot::RobotDescription& robot, const World& world, const MjcfOptions& opt) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(robot.urdf_xml);
  if (!model) throw std::runtime_error(robot.urdf_path + ": urdfdom rejected the URDF");
  const urdf::LinkConstSharedPtr base = model->getLink(robot.base_link);
  if (!base) throw std::runtime_error(robot.urdf_path + ": no base link '" + robot.base_link + "'");

  std::ostringstream o;
  o << "<mujoco model=\"" << robot.name << "_on_" << world.name << "\">\n";
  o << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" boundmass=\"0\" boundinertia=\"0\"/>\n";
  // Euler integrates joint damping implicitly; one thread, fixed dt: bit-identical runs.
  o << "  <option timestep=\"" << num(opt.timestep)
    << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\" solver=\"Newton\" iterations=\"50\" "
       "tolerance=\"1e-10\" cone=\"pyramidal\" impratio=\"" << num(opt.impratio) << "\"/>\n";
  // Constraint rows: 4 per pyramidal contact, plus joint limits and friction loss; the stack MuJoCo
  // allocates grows with njmax^2, so keep it no larger than needed (Simulator::warnings() tells).
  o << "  <size njmax=\"400\" nconmax=\"100\"/>\n";

  bool any_wedge = false;
  for (const auto& g : world.geoms) any_wedge = any_wedge || g.shape == Shape::kWedge;
  if (any_wedge) {
    o << "  <asset>\n";
    for (std::size_t i = 0; i < world.geoms.size(); ++i) {
      const WorldGeom& g = world.geoms[i];
      if (g.shape != Shape::kWedge) continue;
      const double hx = g.size.x() / 2, hy = g.size.y() / 2, hz = g.size.z() / 2;
      // Bottom rectangle, then the top edge over +x: the ramp rises from x = -hx to x = +hx.
      o << "    <mesh name=\"wedge_" << i << "\" vertex=\"" << num(-hx) << " " << num(-hy) << " " << num(-hz) << "  "
        << num(hx) << " " << num(-hy) << " " << num(-hz) << "  " << num(hx) << " " << num(hy) << " " << num(-hz)
        << "  " << num(-hx) << " " << num(hy) << " " << num(-hz) << "  " << num(hx) << " " << num(-hy) << " "
        << num(hz) << "  " << num(hx) << " " << num(hy) << " " << num(hz) << "\"/>\n";
    }
    o << "  </asset>\n";
  }

  o << "  <worldbody>\n";
  const std::string terrain_attr = " group=\"" + std::to_string(kTerrainGroup) +
                                   "\" contype=\"1\" conaffinity=\"0\" condim=\"3\" friction=\"" +
                                   num(opt.terrain_friction) + " 0.005 0.0001\"";
  o << "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" pos=\"0 0 " << num(world.ground.z) << "\""
    << terrain_attr << "/>\n";
  // Terrain geoms stay in the world body: MuJoCo 2.2.2's broad phase pairs bodies, and measured
  // here, static bodies per geom or per 0.5 m cell cost more than they cull (sparse stepping
  // stones: 57 us a step in the world body, 75 us in cells, 85 us one body each).
  for (std::size_t i = 0; i < world.geoms.size(); ++i) {
    const WorldGeom& g = world.geoms[i];
    o << "    <geom name=\"" << terrain_geom_name(i) << "\" pos=\"" << vec(g.pos) << "\" quat=\""
      << quat(geom_rotation(g)) << "\"";
    switch (g.shape) {
      case Shape::kBox: o << " type=\"box\" size=\"" << vec(g.size / 2) << "\""; break;
      case Shape::kCylinder: o << " type=\"cylinder\" size=\"" << num(g.radius) << " " << num(g.length / 2) << "\""; break;
      case Shape::kSphere: o << " type=\"sphere\" size=\"" << num(g.radius) << "\""; break;
      case Shape::kCapsule:
        o << " type=\"capsule\" size=\"" << num(g.radius) << " " << num(g.length / 2 - g.radius) << "\"";
        break;
      case Shape::kWedge: o << " type=\"mesh\" mesh=\"wedge_" << i << "\""; break;
    }
    o << terrain_attr << "/>\n";
  }

  o << "    <body name=\"" << robot.base_link << "\" pos=\"0 0 " << num(robot.nominal_base_height) << "\">\n";
  o << "      <freejoint name=\"root\"/>\n";
  Writer(robot, opt).body(*base, o, 3);
  o << "    </body>\n";
  o << "  </worldbody>\n";

  o << "  <actuator>\n";
  for (std::size_t i = 0; i < robot::kNumJoints; ++i) {
    const double e = robot.limits[i].tau_max;
    o << "    <motor name=\"" << robot.joint_names[i] << "\" joint=\"" << robot.joint_names[i]
      << "\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"" << num(-e) << " " << num(e) << "\"/>\n";
  }
  o << "  </actuator>\n";
  o << "</mujoco>\n";
  return o.str();
}

}  // namespace quadpips::sim
