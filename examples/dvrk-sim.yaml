# The dVRK backend against the simulator served over ROS 1 (docs/dvrk.md, "The simulator
# over ROS"):
#
#   roscore &
#   reel sim serve-ros scenes/easy-7.yaml --seed 0 &
#   reel run trees/grasp_thread.yaml --backend dvrk --robot examples/dvrk-sim.yaml
#
# The registration files are what `reel sim serve-ros … --registration-out examples/dvrk-sim`
# writes for the shipped scenes (they share the camera and the arm bases); the safety section
# is that command's safety.json for scenes/easy-7.yaml (the simulator's own limits).

# master_uri: http://localhost:11311   # default: ROS_MASTER_URI, else this
node_name: reel
connect_timeout_s: 10

arms:
  psm1:
    namespace: /PSM1
    registration: {file: dvrk-sim/PSM1-registration-dVRK.json}   # frame from the name: dVRK
    max_speed_m_s: 0.04          # the simulated arms' speed (sets move deadlines)
    max_angular_speed_rad_s: 1.5
    jaw_speed_rad_s: 1.5
  psm2:
    namespace: /PSM2
    registration: {file: dvrk-sim/PSM2-registration-dVRK.json}
    max_speed_m_s: 0.04
    max_angular_speed_rad_s: 1.5
    jaw_speed_rad_s: 1.5

camera:
  left: /sim_camera/left/image_rect_color
  right: /sim_camera/right/image_rect_color
  left_info: /sim_camera/left/camera_info     # the rectified pair's calibration
  right_info: /sim_camera/right/camera_info
  sync_tolerance_s: 0.005
  frame_timeout_s: 10.0          # the simulator's server publishes at 5 Hz, once a subscriber has connected

timing:
  liveness_timeout_s: 0.5
  deadline_factor: 3.0           # the simulator may run slower than real time on a busy machine
  deadline_margin_s: 2.0

safety:
  workspace_min_m: [-0.12, -0.12, 0.01]
  workspace_max_m: [0.12, 0.12, 0.25]
  min_clearance_m: 0.0
  tissue_plane: {point_m: [0.09599999999999997, 0.06884252143782452, 0.1301694575981349], normal: [0.0, -0.39391929857916763, -0.9191450300180575]}
  max_step_m: 0.12
  max_servo_step_m: 0.005
  max_speed_m_s: 0.1
  jaw_min_rad: -0.35
  jaw_max_rad: 1.1
