# QuadPiPS perception settings. Every key is documented in README-perception.md (meaning, unit,
# range, default). Missing keys take the defaults (PARAMETERS.md, "Egocan").
egocan:
  cylinder_width: 256          # px, w_cyl (360 deg)
  cylinder_height: 120         # px, h_cyl
  cap_size: 256                # px, w_cap = h_cap of I_low and I_up (<= 256, the floor message)
  v_fov_deg: 60                # deg, elevation band of the cylinder (72 on hardware)
  f_low: 0                     # px per unit x/|y|; 0 = the paper's v_fov * cap_size / 4
  upper_cap: true              # keep I_up (overhead obstacles, the paper's future work)
  attrition_fix: splat         # off (the paper's image) | subpixel | splat
  same_surface: 0.03           # relative key difference that counts as one surface (splat)
  newest_wins: true            # a new frame's point replaces older content of its pixel
  reference_floor_depth: 0.34  # m below the camera for empty floor pixels until measured
  label_tolerance: 0.03        # relative depth agreement of a stored point with a labelled frame
  label_max_age_s: 0.5         # s, labels of an older frame are not applied
  propagate_rate_hz: 200       # Hz, >= 150 (the executive's egocan_propagate: 5 ms)
  depth_conditioning:
    min_range: 0.1             # m
    max_range: 10.0            # m
    decimation: 1              # 1 | 2 (2 on hardware, as the RealSense decimation filter)
    hole_filling: off          # off | from_left | farthest | nearest (farthest on hardware)
  normals:
    radius: 2                  # 0 = the paper's forward differences; r: (2r+1)^2 window
    max_jump: 0.05             # relative depth jump between neighbours that is a discontinuity

# The camera task's health check of every raw frame (perception/depth_check): a bad frame is
# counted and dropped; no good frame for the monitor's depth_timeout (control.yaml) stands the
# robot. Valid depths are the robot camera's own range (robot YAML camera.min_range, max_range).
depth_check:
  max_out_of_range_fraction: 0.01  # finite but out of range, or infinite (a live camera writes NaN)
  min_valid_fraction: 0.05     # fewer valid pixels: a blind frame
  loss_ratio: 0.3              # valid fraction below this x its running mean: a sudden loss
  mean_rate: 0.05              # weight of a good frame in that running mean
  frozen_frames: 10            # bit-identical sampled pixels this many frames in a row: frozen
  stride: 7                    # every 7th pixel is sampled

# The terrain under a swing (ours): the MPC lifts a swing over the highest egocan floor point near
# the line between its ends (control.yaml mpc.swing_clearance over it).
swing_terrain:
  corridor: 0.06               # m, half-width around the line of foot centres (xy)
  max_rise: 0.30               # m above the higher end; higher points are ignored (walls)
  min_points: 3                # the height of the 3rd highest point counts (one stray pixel does not)

# The steppability task (5 Hz, low priority): conditioning + the network on the newest depth frame;
# its labels go to the egocan with that frame's pose (egocan.label_*).
steppability:
  model: ../modules/perception/steppability/model/steppability.onnx  # relative to this file
  input_width: 160             # px, the model's input (raw frames: this times a power of two)
  input_height: 120            # px
  threads: 1                   # OpenCV DNN threads of the task
  max_age_s: 0.5               # s, an older newest frame is not labelled
