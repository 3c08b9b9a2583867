#pragma once
// Swing-foot trajectories (Control II, item 2): lift-off to touchdown, terrain-aware. The
// horizontal path is a quintic blend (zero velocity and acceleration at both ends); the height
// rises on a quintic to an apex that clears the highest terrain between lift-off and touchdown by
// a margin, then descends on a quintic that arrives with a chosen downward speed (0: touches down
// gently; > 0: presses into the ground so the contact is made even if the ground is a little
// higher than believed). Evaluation is allocation-free.
#include <Eigen/Core>

namespace quadpips::control {

struct SwingConfig {
  double apex_height = 0.08;        // m above the higher end point (legged_control: 0.08)
  double clearance = 0.05;          // m above the highest terrain between the end points
  double touchdown_speed = 0.0;     // m/s downward at touchdown
  double apex_fraction = 0.5;       // where in the swing the apex falls, (0, 1)
};

struct SwingSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

class SwingTrajectory {
 public:
  SwingTrajectory() = default;
  // `terrain_max_z`: the highest terrain point between lift-off and touchdown (world z), e.g. from
  // the planar regions under the straight line; pass -inf when unknown.
  SwingTrajectory(const Eigen::Vector3d& liftoff, const Eigen::Vector3d& touchdown, double duration,
                  double terrain_max_z, const SwingConfig& cfg);
  // The same trajectory from its apex (world z) instead of the terrain: what a copy of a
  // planned swing needs (the MPC's solution message carries these, the WBC rebuilds the swing).
  static SwingTrajectory through_apex(const Eigen::Vector3d& liftoff, const Eigen::Vector3d& touchdown, double duration,
                                      double apex_z, double apex_fraction, double touchdown_speed) noexcept;

  // Sample at time t since lift-off (clamped to [0, duration]).
  SwingSample at(double t) const noexcept;
  double duration() const { return T_; }
  double apex_z() const { return apex_; }
  const Eigen::Vector3d& liftoff() const { return p0_; }
  double apex_fraction() const { return ta_ / T_; }
  double touchdown_speed() const { return vd_; }
  // The largest vertical foot speed |v_z| over the swing (m/s): what the legs must give to
  // follow its height profile.
  double peak_vertical_speed() const noexcept;

 private:
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero(), p1_ = Eigen::Vector3d::Zero();
  double T_ = 1.0, apex_ = 0.0, ta_ = 0.5, vd_ = 0.0;
};

// The terrain a swing passes over, from perception (the stack gives the egocan floor's): the
// highest terrain point (world z) under the foot's way from lift-off a to touchdown b (foot
// centres, world), or -infinity when unknown. Allocation-free; called per planned swing.
class SwingTerrain {
 public:
  virtual ~SwingTerrain() = default;
  virtual double highest_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept = 0;
};

// Quintic s(u) on [0, 1] from 0 to 1 with zero first and second derivatives at both ends:
// value, first and second derivative with respect to u.
void quintic_blend(double u, double& s, double& ds, double& dds) noexcept;

}  // namespace quadpips::control
