# ANYbotics ANYmal C for QuadPiPS. Every key is documented in README.md (meaning, unit, range).
# Numbers from ROBOTS.md; where a choice was made the comment says which.
name: anymal_c
urdf: anymal_c.urdf             # relative to this file
base_link: base
joints: [LF_HAA, LF_HFE, LF_KFE, RF_HAA, RF_HFE, RF_KFE, LH_HAA, LH_HFE, LH_KFE, RH_HAA, RH_HFE, RH_KFE]
feet: [LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT]
foot_radius: 0.03               # m, the URDF's foot sphere
nominal:
  # HAA 0, HFE +-0.52 (front +, hind -), KFE -+0.8 (front -, hind +): the top of ROBOTS.md's HFE
  # range, which keeps each foot within 4 cm of being under its HFE.
  joints: [0.0, 0.52, -0.8, 0.0, 0.52, -0.8, 0.0, -0.52, 0.8, 0.0, -0.52, 0.8]
  # m. The URDF's offsets give a foot centre 0.548 m under the base origin, plus the 0.03 m foot
  # radius (ROBOTS.md quotes 0.5-0.56 m for the stance in general).
  base_height: 0.578
gains:
  # Our choice for standing (ROBOTS.md gives none): 80 Nm drives, ~11 Nm per knee to carry 45 kg,
  # so Kp 120 holds the stance within 0.1 rad.
  kp: [120.0, 120.0, 120.0]
  kd: [3.0, 3.0, 3.0]
sim:
  joint_damping: 1.0            # N m s / rad (ROBOTS.md)
  armature: 0.05                # kg m^2, our estimate of the drive's reflected rotor inertia
  joint_friction: 0.1           # N m (ROBOTS.md)
  foot_friction: 0.8            # Coulomb coefficient, foot sphere on terrain
  # MuJoCo's friction-to-normal impedance ratio of the foot contacts (ours; MuJoCo's default 1
  # lets a loaded foot creep below its friction limit: ANYmal C's stance foot slid 2.4 cm down a
  # 9 deg ramp in 0.8 s into a divot; the Menagerie's quadrupeds raise it for the same reason).
  contact_impratio: 5.0
camera:
  # RealSense D435i on the front of the base, pitched 0.5 rad down.
  parent: base
  position: [0.38, 0.0, 0.02]   # m, camera centre in the base frame
  pitch: 0.5                    # rad, positive pitches the optical axis down
  width: 640
  height: 480
  # ROBOTS.md quotes 87 x 58 deg FOV, which is the 16:9 (1280x720) stream. The 640x480 depth stream
  # of a D435 has fx = fy = 383 px or so (about 80 x 64 deg); we use 382.6.
  fx: 382.6
  fy: 382.6
  cx: 319.5
  cy: 239.5
  rate_hz: 30                   # Hz on the robot (the simulation may render at 60)
  min_range: 0.1                # m
  max_range: 10.0               # m
