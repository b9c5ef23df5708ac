# gvio bench --suite hard: sequences as hard as real recordings (issue #23). Every sequence
# is the `gvio sim` command line after `sim:` (fixed seeds; `{shared}` is the shared/ folder
# beside the source tree, $GVIO_SHARED_DIR when set). `half: tune` sequences may be looked at
# while tuning; `half: test` ones are the held-out report (odd seeds tune, even seeds test).
# Every sequence carries a real camera's vignetting and auto-exposure and a consumer IMU's
# errors at a mild level; each then stresses one thing (or a combination) at full strength.
# Model of each option: docs/simulator.md. Table layout and commands: docs/pipeline.md.
name: hard
description: >
  Full-length EuRoC-motion replays (one with the recorded IMU), a fast street, VIODE-like
  dynamic levels, night, photo-textured glossy rooms, camera-IMU and left-right time offsets,
  stereo aliasing and near objects, a poor IMU, and combinations.
configs:
  - "default"
  - "s-klt:frontend.stereo.matcher=klt"
  - "raw-dense:frontend.verifier.mode=none;frontend.covariance.weighting=false"
  - "+uncertainty:frontend.verifier.mode=uncertainty;frontend.covariance.weighting=false"
  - "+epipolar:frontend.verifier.mode=uncertainty+epipolar;frontend.covariance.weighting=false"
sequences:
  # Real motion, whole length (EuRoC ground truths), the room fitted around the path.
  - {name: mh01, half: tune, sim: "--seed 101 --trajectory {shared}/fixtures/euroc-gt/MH_01_easy.txt --degrade vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: mh02, half: test, sim: "--seed 102 --trajectory {shared}/fixtures/euroc-gt/MH_02_easy.txt --degrade vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: mh03, half: tune, sim: "--seed 103 --trajectory {shared}/fixtures/euroc-gt/MH_03_medium.txt --degrade vignette:0.4,autoexposure:0.5,specular:0.5 --imu-errors 0.3"}
  - {name: v101-real-imu, half: test, sim: "--seed 104 --trajectory {shared}/fixtures/euroc-gt/V1_01_easy.txt --imu-from {shared}/fixtures/euroc/V1_01_static95 --degrade vignette:0.4,autoexposure:0.4"}
  - {name: v102, half: tune, sim: "--seed 105 --trajectory {shared}/fixtures/euroc-gt/V1_02_medium.txt --degrade vignette:0.5,autoexposure:0.6,lowlight:0.5 --imu-errors 0.3"}
  - {name: v201, half: test, sim: "--seed 106 --trajectory {shared}/fixtures/euroc-gt/V2_01_easy.txt --degrade vignette:0.5,autoexposure:0.5,specular:0.5 --imu-errors 0.3"}
  - {name: v202, half: tune, sim: "--seed 107 --trajectory {shared}/fixtures/euroc-gt/V2_02_medium.txt --degrade vignette:0.5,autoexposure:0.6,lowlight:0.5 --imu-errors 0.3"}
  # A fast street (open sky, far facades).
  - {name: street-fast-a, half: tune, sim: "--seed 111 --scene street --motion fast --duration 30 --degrade vignette:0.5,autoexposure:0.7 --imu-errors 0.3"}
  - {name: street-fast-b, half: test, sim: "--seed 112 --scene street --motion fast --duration 30 --degrade vignette:0.5,autoexposure:0.7 --imu-errors 0.3"}
  # VIODE-like dynamic levels: none / low / mid / high (rotating bodies covering most of the view).
  - {name: dyn-none, half: tune, sim: "--seed 121 --duration 30 --degrade vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: dyn-low, half: test, sim: "--seed 122 --duration 30 --degrade vignette:0.4,autoexposure:0.4,dynamic:0.3 --imu-errors 0.3"}
  - {name: dyn-mid, half: tune, sim: "--seed 123 --duration 30 --degrade vignette:0.4,autoexposure:0.4,dynamic:0.6 --imu-errors 0.3"}
  - {name: dyn-high, half: test, sim: "--seed 124 --duration 30 --degrade vignette:0.4,autoexposure:0.4,dynamic:1.0 --imu-errors 0.3"}
  - {name: dyn-high-t, half: tune, sim: "--seed 125 --duration 30 --degrade vignette:0.4,autoexposure:0.4,dynamic:1.0 --imu-errors 0.3"}
  # Night: little light, strong vignetting, an auto-exposure loop hunting.
  - {name: night-a, half: tune, sim: "--seed 131 --duration 30 --degrade lowlight:1,autoexposure:1,vignette:1 --imu-errors 0.3"}
  - {name: night-b, half: test, sim: "--seed 132 --duration 30 --degrade lowlight:1,autoexposure:1,vignette:1 --imu-errors 0.3"}
  # Photo-textured rooms (real EuRoC frames as textures) with glossy surfaces.
  - {name: photo-glossy-a, half: tune, sim: "--seed 141 --duration 30 --textures {shared}/fixtures/euroc/V1_01_static95/mav0/cam0/data --degrade specular:1,vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: photo-glossy-b, half: test, sim: "--seed 142 --duration 30 --textures {shared}/fixtures/euroc/V1_01_static95/mav0/cam0/data --degrade specular:1,vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  # Camera-IMU time offset (Kalibr's t_imu = t_cam + S, not told to the estimator) and a left/right trigger offset.
  - {name: offset-a, half: tune, sim: "--seed 151 --duration 30 --motion fast --time-offset 0.02 --trigger-offset 0.003 --degrade vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: offset-b, half: test, sim: "--seed 152 --duration 30 --motion fast --time-offset -0.03 --trigger-offset 0.005 --degrade vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  # Stereo aliasing (periodic textures), textureless walls, objects at 0.3-1 m.
  - {name: stereo-hard-a, half: tune, sim: "--seed 171 --duration 30 --degrade repetitive:1,textureless:1,nearobjects:1,vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  - {name: stereo-hard-b, half: test, sim: "--seed 172 --duration 30 --degrade repetitive:1,textureless:1,nearobjects:1,vignette:0.4,autoexposure:0.4 --imu-errors 0.3"}
  # A poor consumer IMU (scale, misalignment, g-sensitivity, bias steps) on fast motion.
  - {name: imu-poor-a, half: tune, sim: "--seed 181 --duration 30 --motion fast --imu-errors 1 --degrade vignette:0.4,autoexposure:0.4"}
  - {name: imu-poor-b, half: test, sim: "--seed 182 --duration 30 --motion fast --imu-errors 1 --degrade vignette:0.4,autoexposure:0.4"}
  # Combinations at strength 1 (both broke a gvio configuration in issue #23's first look).
  - {name: combo-blur-dark, half: tune, sim: "--seed 161 --duration 20 --motion fast --degrade blur:1,lowlight:1,autoexposure:0.5 --imu-errors 0.3"}
  - {name: combo-street-flat, half: test, sim: "--seed 162 --duration 20 --scene street --motion fast --degrade lowtexture:1,exposure:1,autoexposure:0.5 --imu-errors 0.3"}
