# gvio preset for EuRoC MAV sequences (ASL layout). Calibration is read from the dataset's
# mav0/*/sensor.yaml. Every parameter is listed with its meaning; change any with --set key=value.
pipeline:
  threaded: true  # run the front-end and back-end on two threads joined by a bounded queue
  queue_capacity: 4  # frames buffered between the threads
  prefetch_frames: 4  # frames read and decoded ahead on a reader thread, overlapping image decoding with tracking (0: read in the front-end's thread)
  realtime: false  # pace frames at their timestamps like a live sensor
  max_frames: 0  # stop after this many frames (0: all)
  start_frame: 0  # skip this many frames at the start
  progress: true  # print a progress line on stderr
  gyro_prior: true  # predict feature positions from the gyro-integrated rotation
  lost_min_features: 8  # tracking is lost below this many stereo features (for lost_frames frames)
  lost_frames: 10  # consecutive poor frames that declare loss
  max_time_gap_s: 0.5  # a longer gap between frames or IMU samples restarts the estimator (s)
  restart_continue: false  # after a tracking loss, restart from the last state propagated by the IMU (same world frame) instead of re-initializing and stitching
  success_min_ratio: 0.9  # a run succeeds if it has poses for at least this fraction of its frames
  health:
    max_speed_mps: 10.0  # report health: diverged when the trajectory moves faster than this (m/s)
    max_accel_mps2: 50.0  # report health: diverged when consecutive poses imply a larger acceleration (jump) (m/s^2)
    max_static_violations: 3  # report health: diverged when this many frames move faster than backend.zupt.max_static_speed while IMU and images say static
    max_relative_ate: 0.05  # report health, with ground truth only: ATE RMSE / path length above this is reported as ground_truth.ok = false (not part of success or the ground-truth-free verdict)
  map_keyframe_dist_m: 0.25  # mapping: a frame is mapped after the camera moved this far since the last one (m)
  map_keyframe_angle_deg: 10.0  # mapping: ... or turned this much (deg)
frontend:
  detector:
    cell_px: 35  # grid cell side (px) for FAST detection
    max_per_cell: 2  # max features (tracked + new) per cell
    fast_threshold: 20  # nominal FAST threshold per cell
    fast_threshold_min: 5  # lowest FAST threshold the per-cell adaptation may reach
    fast_threshold_step: 5  # threshold decrement per retry where a cell yields no corner
    mask_radius_px: 10  # no new feature within this radius of an existing one (px)
    border_px: 8  # no feature closer than this to the border (px)
    max_features: 0  # cap on features per frame (0 = none)
    prune_tracked: true  # drop tracked features beyond the cell budget or within the mask radius of longer tracks
    prune_cell_slack: 1  # tracked features may exceed max_per_cell by this much before pruning
  klt:
    win_px: 9  # KLT window side (px)
    retry_win_px: 21  # points lost with win_px are tracked again with this wider window (0 = off)
    pyr_levels: 3  # KLT pyramid levels above the base image
    max_iters: 10  # KLT iterations per level
    eps: 0.03  # KLT convergence threshold (px)
    fb_max_px: 0.5  # forward-backward error limit (px)
    min_eig: 0.0001  # KLT minimum eigenvalue of the window's gradient matrix
    impl: "gvio"  # Lucas-Kanade kernel: gvio (float; AVX2 or AVX-512 where the CPU has them) or OpenCV's calcOpticalFlowPyrLK (gvio|opencv)
    normalize_brightness: false  # scale each image to a fixed mean/std before KLT (global gain/offset invariance)
    gain_compensation: false  # per-window gain compensation in gvio's LK kernel (exposure steps, flicker, left/right gain)
  dense:
    preset: "fast"  # OpenCV DIS optical flow preset (ultrafast|fast|medium)
    finest_scale: -1  # DIS finest scale (0 = full resolution; -1 = preset)
    grad_desc_iters: -1  # DIS gradient descent iterations (-1 = preset)
    var_refine_iters: 0  # DIS variational refinement iterations (0 = off: sharper flow at the features; -1 = preset)
    fb_cap_px: 8.0  # left-right consistency error is clamped here before min-max normalization (px)
    norm_eps: 1e-06  # epsilon of the min-max normalization (paper eq. 6)
  stereo:
    matcher: "dense"  # stereo matcher: klt (S-KLT), dense (DIS flow), searaft (learned) (klt|dense|searaft)
    rematch_lost_right: true  # also stereo-match features whose right track was lost
    max_rematch_tries: 3  # a feature whose stereo match failed this many frames in a row is not retried
    klt_pyr_levels: 3  # pyramid levels of the KLT stereo matcher (large disparities need more)
    klt_win_px: 21  # KLT stereo matcher window side (px; 0 = frontend.klt.win_px)
    klt_init_depth_m: 4.0  # KLT stereo initial guess: left ray at this depth projected right (0 = same pixel)
  temporal:
    tracker: "klt"  # temporal tracker on both streams: klt, dense (DIS flow) or searaft (T-RAFT) (klt|dense|searaft)
    use_rotation_prior: true  # predict tracked positions from the gyro rotation prior when one is given
  verifier:
    mode: "uncertainty+epipolar"  # stereo verification stages (paper eq. 7) (none|uncertainty|uncertainty+epipolar)
    eps_net: 0.5  # reject normalized uncertainty >= eps_net
    eps_geo: 0.005  # epipolar threshold on |z_l^T E z_r| (divided by |E z_r| when normalized: radians)
    normalize_epipolar: true  # divide the epipolar residual by |E z_r| (angle to the epipolar plane)
    verify_temporal_right: true  # also epipolar-check temporally tracked right observations every frame
    depth_check: true  # reject triangulated depth out of range
    min_depth_m: 0.1  # depth range check: minimum (m)
    max_depth_m: 100.0  # depth range check: maximum (m)
  covariance:
    sigma_obs_px2: 1.0  # Sigma_obs: isotropic variance of KLT/detected observations (px^2)
    lambda_px2: 16.0  # lambda of Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (px^2, paper eq. 8)
    weighting: true  # uncertainty-informed covariance for dense/learned matches (off: Sigma_obs)
searaft:
  weights: "models/searaft_xs_sim.safetensors"  # SEA-RAFT checkpoint (.safetensors, official names; see docs/learned.md)
  model: "auto"  # SEA-RAFT architecture: auto (from the file, else S), S (resnet18 depth), M (resnet34), L (M with 12 iterations), XS (gvio's CPU model) (auto|S|M|L|XS)
  iters: 1  # SEA-RAFT refinement iterations (1, 2, 4, 12)
  scale: 0  # SEA-RAFT input resized by 2^scale (0 full, -1 half resolution)
  device: "cpu"  # where SEA-RAFT runs (cpu|cuda)
  threads: 0  # LibTorch intra-op threads for SEA-RAFT (0 = all cores)
  feature_cache: 4  # images whose SEA-RAFT features are kept for reuse across pairs (0 = off)
backend:
  window:
    num_recent: 6  # most recent frames kept in the window
    max_keyframes: 19  # keyframes kept besides the recent frames (>= 2); the oldest is marginalized
  keyframe:
    min_parallax_px: 12.0  # rotation-compensated mean parallax to the last keyframe that makes a keyframe
    min_tracked_ratio: 0.6  # keyframe when fewer than this fraction of the last keyframe's features are tracked
    min_tracked_landmarks: 30  # keyframe when fewer landmarks than this are observed
    max_interval_s: 1.0  # keyframe at least this often (s)
  landmark:
    min_depth: 0.2  # nearest triangulated depth accepted (m)
    max_depth: 40.0  # farthest triangulated depth accepted (m)
    max_stereo_error_px: 3.0  # largest right-image reprojection error of a new stereo triangulation (px)
    max_new_per_keyframe: 150  # most landmarks created in one keyframe
    max_per_frame: 120  # a keyframe creates landmarks until it observes this many (0: no budget); cost per frame grows with it
    grid_px: 64  # cell size (px) of the grid that spreads new landmarks (emptiest cell first)
  loss:
    cauchy_scale: 1.0  # Cauchy loss scale on the whitened reprojection residual (sigmas)
  outlier:
    chi2: 5.991  # chi-square threshold (2 dof) on the whitened residual; 5.991 = 95%
  solver:
    max_iterations: 8  # Levenberg-Marquardt iterations
    function_tolerance: 0.0001  # stop when a step lowers the cost by less than this fraction of it (early stop)
    initial_trust_region_radius: 100000000.0  # first Levenberg-Marquardt trust-region radius (large: near Gauss-Newton steps)
    max_time_s: 0.3  # wall-time safety limit of one solve (s); max_iterations is the normal bound
    engine: "gvio"  # window solver: gvio (structure-exploiting LM, window_solver.hpp) or ceres (gvio|ceres)
    linear_solver: "dense_schur"  # Schur-complement linear solver (landmarks eliminated first) (dense_schur|sparse_schur)
    num_threads: 1  # Ceres threads
    dense_backend: "eigen"  # dense linear algebra of the reduced (Schur) system: Eigen or LAPACK/BLAS (eigen|lapack)
  imu:
    gravity: 9.81  # gravity magnitude (m/s^2), along -z of the world
    noise_scale: 1.0  # multiplies the calibration's IMU noise densities and random walks
    bias_walk_scale: 100.0  # multiplies the bias random walks once more (bias steps, scale and misalignment errors; issue #23's tuning)
    reintegrate_bg_threshold: 0.002  # re-integrate a preintegration when the gyro bias moved more than this (rad/s)
    reintegrate_ba_threshold: 0.05  # re-integrate when the accel bias moved more than this (m/s^2)
    max_gap_s: 0.02  # largest gap between the last IMU sample and a frame that is bridged (s)
  time_offset:
    estimate: true  # estimate the camera-IMU time offset online (t_imu = t_cam + offset, Kalibr's convention), one state of the window
    initial_s: 0.0  # the offset's starting value and prior mean (s)
    prior_sigma_s: 0.02  # standard deviation of the offset's prior (s)
    max_abs_s: 0.1  # the estimate is clamped to +- this (s)
    estimate_right: true  # with estimate: also estimate the right camera's trigger delay after the left (unsynchronised stereo cameras)
    right_prior_sigma_s: 0.005  # standard deviation of the right camera's delay prior, around 0 (s)
  init:
    standstill_window_s: 0.5  # IMU history tested for standstill (s)
    standstill_max_gyro_std: 0.1  # standstill when every gyro axis' std is below this (rad/s)
    standstill_max_accel_std: 1.0  # standstill when every accel axis' std is below this (m/s^2)
    moving_frames: 10  # frames used by the visual-inertial alignment of a moving start
    min_motion_px: 2.0  # mean feature motion over the init frames separating a static from a moving start (px)
    min_features: 20  # stereo features a frame needs to take part in initialization
    prior_sigma_rp: 0.02  # prior sigma of roll/pitch (rad)
    prior_sigma_yaw: 0.001  # prior sigma of yaw (rad)
    prior_sigma_p: 0.001  # prior sigma of position (m)
    prior_sigma_v: 0.1  # prior sigma of velocity (m/s)
    prior_sigma_bg: 0.01  # prior sigma of gyro bias (rad/s)
    prior_sigma_ba: 0.2  # prior sigma of accel bias (m/s^2)
  zupt:
    enabled: true  # zero-velocity update: a static frame (quiet IMU and still image) gets a zero-motion factor (identity relative pose, v = 0)
    window_s: 0.2  # time span of the standstill test (IMU samples and image displacement) (s)
    max_gyro_std: 0.1  # static when every gyro axis' std over the window is below this (rad/s)
    max_accel_std: 1.0  # static when every accel axis' std over the window is below this (m/s^2)
    max_motion_px: 0.3  # static when the median left-image displacement of the tracked features over the window is below this (px; the median ignores moving objects on < 50% of the tracks)
    min_tracks: 20  # tracked features the image test needs (fewer: not static)
    sigma_p: 0.001  # zero-motion factor: sigma of the relative position (m)
    sigma_rot: 0.001  # zero-motion factor: sigma of the relative rotation (rad)
    sigma_v: 0.01  # zero-motion factor: sigma of the velocity (m/s)
    max_static_speed: 0.1  # health: a static frame solved faster than this counts as a static-speed violation (m/s)
  health:
    max_velocity: 30.0  # diverged above this speed (m/s)
    max_bias_g: 0.5  # diverged above this gyro bias (rad/s)
    max_bias_a: 3.0  # diverged above this accel bias (m/s^2)
    lost_min_landmarks: 6  # a frame observing fewer landmarks than this counts towards 'lost'
    lost_frames: 5  # consecutive such frames before status() reports lost
  marginalization:
    eigen_threshold: 1e-12  # relative eigenvalue (Jacobi-scaled prior Hessian) below which a direction is dropped
    fej: true  # linearize prior blocks at their first estimate (FEJ) in later marginalizations
  debug:
    check_marginalization: false  # re-solve around each marginalization and record the state shift (tests only)
mapping:
  enabled: false  # build the uncertainty-aware Gaussian map (map.ply)
  matcher: "dense"  # dense stereo matcher per keyframe (gated by the front-end's verifier) (dense|searaft)
  dense_finest_scale: 1  # DIS finest pyramid level of the keyframe flow (-1 = frontend.dense.finest_scale)
  dense_var_refine_iters: 5  # DIS variational refinement iterations of the keyframe flow (-1 = frontend.dense.var_refine_iters)
  stride_px: 4  # grid step of the sampled left pixels (px)
  border_px: 4  # no samples closer than this to the border (px)
  min_depth_m: 0.2  # nearest kept point (left camera z, m)
  max_depth_m: 12.0  # farthest kept point (left camera z, m)
  sigma_obs_px2: -1.0  # Sigma_obs of eq. 12 (px^2); negative = frontend.covariance.sigma_obs_px2
  lambda_px2: -1.0  # lambda of Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (px^2); negative = front-end's
  refine_iters: 2  # Gauss-Newton steps after the DLT triangulation
  max_sigma_m: 2.0  # drop points whose largest std deviation exceeds this
  max_rel_sigma: 0.3  # drop points whose largest sigma / depth exceeds this
  max_condition: 10000000000.0  # drop points whose H condition number exceeds this
  covariance_mode: "uncertainty"  # Gaussian shape: propagated covariance, fixed spheres, or footprint spheres (uncertainty|isotropic|footprint)
  fixed_scale_m: 0.01  # isotropic mode: scale of every Gaussian (m)
  footprint_k: 0.5  # adds (k * stride * z / f)^2 I to the covariance (the sample's surface patch)
  min_scale_m: 0.001  # smallest Gaussian scale (m)
  max_scale_m: 0.05  # largest Gaussian scale (m)
  opacity_max: 0.95  # opacity of a fully confident Gaussian
  opacity_min: 0.3  # lowest opacity
  voxel_m: 0.02  # voxel size of the fusion hash (m)
  max_gaussians: 1000000  # map size cap (least informative dropped first)
  tile_px: 16  # renderer tile side (px)
  dilation_px2: 0.3  # low-pass variance added to each 2D covariance
  min_alpha: 0.00392156862745  # splat contributions below this alpha are skipped
  background: 0.0  # rendered intensity where the map is empty [0,1]
  render_near_m: 0.2  # renderer near plane (camera z, m)
  render_frustum_margin: 0.15  # Gaussians whose centre projects beyond the image enlarged by this fraction are culled
  render_threads: 1  # renderer threads (tiles are independent)
  photometric_iters: 0  # photometric refinement against the keyframe images: Adam steps, one keyframe each (0 = off; gvio run: once, at the end)
  photometric_params: "appearance"  # photometric refinement fits: appearance (intensities, opacities), means (+ means under their covariance prior), all (+ scales, rotations) (appearance|means|all)
  photometric_lr_colour: 0.02  # photometric refinement: Adam step size of the intensities
  photometric_lr_opacity: 0.05  # photometric refinement: Adam step size of the opacity logits
  photometric_mean_space: "metric"  # photometric refinement: means stepped in metres, or as offsets whitened by their propagated covariance (metric|whitened)
  photometric_lr_mean: 0.001  # photometric refinement: Adam step of the means (metric: m; whitened: standard deviations)
  photometric_lr_scale: 0.005  # photometric refinement: Adam step size of the log scales
  photometric_lr_rotation: 0.002  # photometric refinement: Adam step size of the rotation increments (rad)
  photometric_mean_prior: 0.01  # photometric refinement: weight lambda of the Mahalanobis prior on the means (sigma_I^2)
  photometric_mean_prior_cov: "footprint"  # photometric refinement: the means' prior covariance (uncertainty mode): the propagated one, or + the footprint patch (propagated|footprint)
  photometric_mean_gate: 7.815  # photometric refinement: largest Mahalanobis d^2 of a mean from its start (0 = none)
  photometric_keyframes: 20  # gvio run: keyframe images kept for the refinement (evenly thinned beyond)
  photometric_image_scale: 1.0  # gvio run: the kept keyframe images are resized by this factor, (0, 1]
dataset:
  format: "auto"  # dataset layout (auto: detected from the path) (auto|euroc|tumvi|4seasons|rosbag)
  calibration: ""  # Kalibr camchain for datasets without their own ("": the dataset's; relative to the config folder)
  imu_calibration: ""  # Kalibr IMU yaml ("": the dataset's, or the imu_* values below)
  cam0_topic: "/cam0/image_raw"  # ROS bag: left image topic (sensor_msgs/Image)
  cam1_topic: "/cam1/image_raw"  # ROS bag: right image topic (sensor_msgs/Image)
  imu_topic: "/imu0"  # ROS bag: IMU topic (sensor_msgs/Imu)
  gt_topic: "/odometry"  # ROS bag: ground-truth topic (nav_msgs/Odometry, PoseStamped or TransformStamped; "": none)
  stereo_tolerance_s: 0.001  # left and right stamps within this are one stereo pair (s)
  fourseasons_images: "undistorted"  # 4Seasons: rectified pinhole images or the raw fisheye ones (undistorted|distorted)
  imu_gyro_noise_density: 0.0  # gyro noise density (rad/s/sqrt(Hz)); 0: the dataset's calibration
  imu_gyro_random_walk: 0.0  # gyro random walk (rad/s^2/sqrt(Hz)); 0: the dataset's calibration
  imu_accel_noise_density: 0.0  # accel noise density (m/s^2/sqrt(Hz)); 0: the dataset's calibration
  imu_accel_random_walk: 0.0  # accel random walk (m/s^3/sqrt(Hz)); 0: the dataset's calibration
