# Sim node configuration for the Unitree G1 (29 DoF, MuJoCo Menagerie model converted for
# MuJoCo 2.2.2 by kinema_robot import). Every key kinema_sim knows is listed here with its meaning
# and units; keys left out keep the defaults shown. Use it as the template for another robot.
#
#   kinema_sim --config assets/robots/unitree_g1/sim.yaml validate motion.csv --out report/
#   kinema_sim --config assets/robots/unitree_g1/sim.yaml run

robot:
  # mjcf: the robot MJCF the frames are computed for (what the retarget node loads); frames
  #   must carry its model hash. Required. A relative path is relative to this file; --robot
  #   PATH or --set robot.mjcf=PATH replace it.
  mjcf: g1.xml
  # scene: optional MJCF that includes the robot and adds a floor, lights and textures; frames
  #   carrying its hash are accepted too (--scene PATH).
  scene: scene.xml
  feet: [left_ankle_roll_link, right_ankle_roll_link]  # foot bodies (contact, sliding)
  fps: 30              # Hz, nominal rate of robot frames (RobotFrame carries no rate)

kinematic:
  foot_contact_distance_m: 0.01  # a foot within this of the ground is in contact (sliding)
  self_collision_min_tree_distance: 2  # bodies this close in the tree may touch (1 = parent)
  self_collision_exclude: []     # more body pairs that may touch: [[body_a, body_b], ...]

dynamics:                        # could the ground give the forces the motion needs?
  enabled: true
  smoothing_frames: 5            # odd: the required ground wrench is averaged over these
  contact_tolerance_frames: 1    # contacts this many frames either side support a frame too
  friction_coefficient: 0.7      # foot on floor
  zmp_margin_m: 0.05             # how far outside the support polygon the ZMP may be

physics:
  free: true                     # simulate with a free floating base
  assisted: true                 # simulate with the root held on the reference
  # A fall: the pelvis below this height while the reference pelvis is not (standing: 0.79 m),
  # or its up axis more than fall_max_tilt_rad from the reference's.
  fall_min_root_height_m: 0.45
  fall_max_tilt_rad: 1.0         # rad (57 degrees)
  reset_after_fall: true         # put the robot back on the reference after a fall
  saturation_ratio: 0.99         # an actuator at >= 99 % of its force range is saturated
  assist_frequency_hz: 2.0       # assistance spring-damper: natural frequency, Hz
  assist_damping_ratio: 1.0      # ... and damping ratio (gains scale with mass and inertia)
  # The G1's 29 joints all have position servos (<general> kp 500, per-joint kv, force ranges
  # 5 to 139 N·m), used as they are. A robot with torque motors (or no actuators) needs PD gains:
  pd_kp: 0                       # N·m/rad, default for every joint without a position servo
  pd_kd: 0                       # N·m·s/rad
  pd_gains: {}                   # per joint, name or glob: {"*_knee_joint": [150, 4]}
  torque_limits: {}              # N·m, for joints whose actuator has no force range

checks:                          # pass/fail thresholds (.inf disables an "at most" check)
  max_penetration_m: 0.02        # deepest body-ground penetration (standing touches ~2 mm)
  min_body_height_m: -0.05       # lowest body origin (ProtoMotions: -5 cm)
  max_body_speed_mps: 15.0       # fastest body origin (ProtoMotions: 15 m/s)
  max_joint_speed_radps: 40.0    # fastest joint (ProtoMotions: 40 rad/s)
  joint_speed_limits: {}         # per joint, name or glob, rad/s: {"*_knee_joint": 20}
  max_joint_accel_radps2: 1000.0  # largest finite-difference joint acceleration
  joint_limit_tolerance_rad: 0.01  # how far outside its range a joint may go
  max_self_penetration_m: 0.01   # deepest contact between non-adjacent bodies
  max_foot_slide_mps: 0.1        # mean horizontal foot speed while in contact
  max_tracking_rms_rad: 0.25     # mean RMS joint tracking error, free physics
  max_torque_saturation_fraction: 0.2  # frames with a saturated actuator, free physics
  max_falls: 0                   # falls, free physics
  max_assist_force_ratio: 0.25   # mean root support force / weight, assisted physics
  max_input_loss_fraction: 0.05  # (missing + late frames) / expected frames
  # Dynamic feasibility, calibrated so that real motion capture (the hopping clip) passes.
  max_unsupported_force_ratio: 0.15  # mean force the contacts cannot give / weight
  max_zmp_outside_fraction: 0.2  # supported frames with the ZMP outside the support polygon
  # Reported but not judged: open-loop servo replay with no balance controller falls on real
  # motion capture too, so these measure the missing controller (sim/README.md). [] judges all.
  advisory: [no_fall, torque, assistance]

render:
  enabled: true                  # contact sheet and video (plots never need OpenGL)
  width: 480                     # video frame size, pixels
  height: 360
  shadows: false                 # about 2-3x slower with software rendering
  reflections: false             # mirror images in the floor (the scene drawn twice)
  msaa_samples: 4                # 0 = off (faster)
  video: mp4                     # mp4 (through ffmpeg), gif, none; mp4 falls back to gif
  ffmpeg: ffmpeg                 # the program used for mp4
  video_fps: 10                  # every 3rd frame of a 30 fps motion
  max_video_frames: 600          # longer streams keep every 2nd, 4th, ... frame
  sheet_columns: 4               # contact sheet layout and tile size
  sheet_rows: 2
  tile_width: 288
  tile_height: 216
  camera_distance_m: 2.6         # free camera following the pelvis
  camera_azimuth_deg: 140
  camera_elevation_deg: -15
  camera_height_m: 0.75          # look-at height (the G1 is 1.32 m tall)
  show_physics: true             # draw the free-physics robot too, in orange,
  physics_offset_m: 0.9          # this far to the camera's right (0: overlaid, translucent)

stream:
  realtime: true                 # play frames at their nominal times
  buffer_frames: 90              # playout buffer; overflow drops the oldest frame
  delay_s: 0.1                   # playout delay after a stream's first frame
  idle_timeout_s: 3.0            # a stream without frames for this long ends
  report_period_s: 1.0           # rolling sim/report period
  max_streams: 8                 # streams played at once (each its own simulation)

network:
  retarget_endpoint: ipc:///tmp/kinema/retarget.pub  # robot/frame, robot/description
  pub_endpoint: ipc:///tmp/kinema/sim.pub            # sim/report, sim/status (bind)
  allow_remote: false            # permit binding a non-loopback tcp address

output_dir: ""                   # streaming: report files per finished stream under DIR/<stream>/
threads: 2                       # batch: stages (free, assisted, kinematic) in parallel
