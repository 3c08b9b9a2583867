# QuadPiPS planar regions: superpixels over the egocan floor (paper Sec. IV-D), convex regions
# (Sec. IV-E) and the elevation-map baseline (EM-MPC, Sec. VIII-B). Every key is documented in
# README-regions.md (meaning, unit, range, default). Missing keys take the defaults.
superpixels:
  max_abs_y: 1.0               # m, kept: |y| in (0, max_abs_y]
  min_normal_up: 0.9           # kept: n . (0, -1, 0) >= this (the paper's text: 0.5; authors: 0.9)
  accept_unknown_label: false  # drop pixels still unlabelled (the paper); the steppability row labels them at 5 Hz
  default_ground: true         # never-observed pixels take the start floor (Sec. IV-D2)
  default_ground_depth: 0.337  # m below the camera at the first update (Go2 standing)
  default_ground_radius: 0.5   # m around the start: its own stance (1 m made regions over pits, 0.3 left the foothold search no start stance); 0 = everywhere (the paper)
  k_des: 175                   # desired superpixels (150 in the authors' simulation, 125 hardware)
  n_iter: 5                    # SLIC rounds
  w_n: 25                      # weight of d_n (normal deviation)
  w_p: 100                     # weight of d_p (distance to the cluster plane)
  w_w: 25                      # weight of d_w (Euclidean distance to the centre)
  w_c: 0                       # weight of d_c (pixel distance to the centre)
  d_n_max: 2.0                 # normaliser of d_n
  d_p_max: 1.0471976           # normaliser of d_p (the authors: v_fov in rad)
  d_w_max: 1.0471976           # normaliser of d_w (the authors: v_fov in rad)
  d_c_max: 0                   # px normaliser of d_c; 0 = sqrt(2) s
  ransac_iterations: 25        # hypotheses at most
  ransac_samples: 10           # pixels per hypothesis (least squares)
  ransac_eval: 64              # pixels a hypothesis is scored on (0 = all, at most 256)
  ransac_inlier: 0.01          # m, |y - (a x + b + c z)|
  ransac_confidence: 0.99      # adaptive stop; 0 = always ransac_iterations
  seed: 1                      # RANSAC random stream
  region_inlier: 0.02          # m, a pixel stays in its segment within this of the plane
  region_normal_deg: 20        # deg, ... and within this of the normal (8 kept 42 % of the flat floor)
  min_support: 12              # px, smallest segment
  warm_start: true             # seed from the previous update's clusters moved by T_move
  warm_n_iter: 2               # SLIC rounds of a warm-started update
  warm_hysteresis: 0.2         # warm start: the d_w, d_c terms of a pixel's previous cluster scaled by 1 - this (0 = off)
regions:
  inset: 0.0                   # m, real edges move in by this (Go2: foot 0.022 + margin); 0 = off
  probe: 0.01                  # m, how far outside an edge the support test looks
  support_tolerance: 0.02      # m, a probed pixel this close to the plane supports the edge
  grow_internal: true          # internal edges move out by half a pixel (seamless tiling)
  min_area: 0.0004             # m^2, smaller regions are dropped
  max_vertices: 24             # per region (<= 24, the message)
  crease_deg: 4                # deg, nearby segments whose normals differ more are cut at their planes' line; 0 = off
  crease_reach: 0.05           # m, that line lies within this of the other segment's hull
  wall_inset: 0.0              # foot radii a wall edge (terrain rising beyond it) moves in by, beyond inset; 0 = off (1.0 tried: docs/benchmark.md)
  wall_reach: 2.0              # foot radii beyond an edge the wall test looks
  wall_slope_deg: 45           # deg, terrain rising more steeply than this from the edge is a wall
elevation_map:
  resolution: 0.04             # m per cell
  size: 80                     # cells per side (3.2 m), centred on the camera
  pixel_stride: 2              # every 2nd pixel in u and v (the downsampled cloud)
  min_range: 0.1               # m
  max_range: 3.0               # m
  noise_a: 0.001               # 1/m, sigma(d) = a d^2 + b
  noise_b: 0.0005              # m
  min_variance: 1.0e-6         # m^2
  mahalanobis: 2.5             # consistent measurements fuse (Kalman), others see README
  multi_height_variance: 1.0e-4  # m^2 added when a later frame disagrees
  process_variance: 0.0        # m^2 added to every known cell per update
em_planes:
  inpaint: true                # fill occlusion holes
  inpaint_layers: 5            # wavefronts (0 = the whole map)
  median: 3                    # odd median filter size (1 = off)
  window: 3                    # odd sliding window of the plane extraction
  max_rms: 0.02                # m, planar window residual
  max_tilt_deg: 35             # deg, planar window tilt
  ransac_distance: 0.025       # m, plane inlier distance
  ransac_angle_deg: 25         # deg, plane inlier normal angle
  ransac_iterations: 50        # hypotheses per plane
  min_cells: 4                 # cells per plane, piece and region
  max_regions_per_piece: 64    # convex regions grown in one connected piece
  cell_extent: false           # polygons through the outer cell centres (false) or borders (true)
  seed: 1                      # RANSAC random stream
