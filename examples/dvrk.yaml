# A dVRK configuration for `reel run TREE --backend dvrk --robot dvrk.yaml` (every field is
# described in docs/dvrk.md). Relative paths are relative to this file.

# ROS master; default: the ROS_MASTER_URI environment variable, else http://localhost:11311.
master_uri: http://localhost:11311
# This node's name on the ROS graph.
node_name: reel
# Connecting (master, topic checks, first operating_state) must finish within this (s).
connect_timeout_s: 5

arms:
  psm1:
    # The arm's CRTK namespace: /PSM1/measured_cp, /PSM1/move_cp, …
    namespace: /PSM1
    # camera_T_base from dvrk_camera_registration. A *-dVRK.json file is in the dVRK camera
    # frame (x and y flipped from OpenCV's), a *-open-cv.json file in the OpenCV frame; other
    # names need `frame: dvrk` or `frame: opencv`.
    registration: {file: PSM1-registration-dVRK.json}
    # Sent when the arm asks for its tool type after homing (dVRK simulation, or a tool
    # without a Dallas chip).
    tool_type: LARGE_NEEDLE_DRIVER:400006
    # The speeds the arm's move_cp trajectories reach: move deadlines come from them.
    max_speed_m_s: 0.02
    max_angular_speed_rad_s: 0.5
    jaw_speed_rad_s: 1.0
  psm2:
    namespace: /PSM2
    registration: {file: PSM2-registration-dVRK.json}
    tool_type: LARGE_NEEDLE_DRIVER:400006
    max_speed_m_s: 0.02
    max_angular_speed_rad_s: 0.5
    jaw_speed_rad_s: 1.0

camera:
  # Rectified images from stereo_image_proc, with their camera_info (the calibration).
  left: /jhu_daVinci/left/image_rect_color
  right: /jhu_daVinci/right/image_rect_color
  left_info: /jhu_daVinci/left/camera_info
  right_info: /jhu_daVinci/right/camera_info
  # Or raw images rectified here with a stereo calibration file (OpenCV FileStorage YAML:
  # K1, K2, D1, D2, R, T, ImageSize), giving the unit of T:
  # left: /jhu_daVinci/left/image_raw
  # right: /jhu_daVinci/right/image_raw
  # calibration: endoscope-calibration.yaml
  # calibration_unit_m: 0.001
  # rectify: true
  # A left and a right image are one pair when their stamps differ by at most this (s).
  sync_tolerance_s: 0.02
  # capture_stereo waits this long for a pair taken after it asked (s).
  frame_timeout_s: 2.0

timing:
  # No measured_cp or jaw/measured_js for this long: the link is lost, commands fail and
  # nothing is sent to the arm until it is seen again (the dVRK publishes at 100 Hz).
  liveness_timeout_s: 0.3
  # A move fails as a timeout after deadline_factor × (distance / speed) + deadline_margin_s:
  # an unreachable goal leaves the real arm busy forever.
  deadline_factor: 2.0
  deadline_margin_s: 1.0
  enable_timeout_s: 5
  home_timeout_s: 30
  # After a motion, a sample stamped after it must arrive within this (s).
  fresh_sample_timeout_s: 0.5
  # After advertising a command topic, the dVRK must connect to it within this (s).
  subscriber_timeout_s: 2

# The safety filter in front of every command (camera frame, m), as on the simulator.
safety:
  workspace_min_m: [-0.06, -0.05, 0.04]
  workspace_max_m: [0.06, 0.05, 0.16]
  min_clearance_m: 0.001
  # The tissue plane used until perception has estimated the tissue.
  tissue_plane: {point_m: [0.0, 0.0, 0.12], normal: [0.0, 0.0, -1.0]}
  max_step_m: 0.03
  max_servo_step_m: 0.002
  max_speed_m_s: 0.02
  jaw_min_rad: -0.35
  jaw_max_rad: 1.05
