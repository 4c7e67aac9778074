# Retargeting config of kinema_humanoid: SMPL motion -> this robot. Every key kinema_retarget
# reads is listed here with its meaning and units; a key left out keeps the default shown.
# Unknown keys are errors (a typo never silently becomes a default). Use this file as the
# template for another robot: a MuJoCo humanoid needs a config like this one and no code.
#
#   kinema_retarget --config assets/robots/kinema_humanoid/retarget.yaml run
#   kinema_retarget --config assets/robots/kinema_humanoid/retarget.yaml batch clip.npy out.csv
#   kinema_retarget ... --set solver.iterations=8 --set contact.enabled=false   (overrides)
#
# Conventions: the robot is Z up and faces +X in its zero pose (MuJoCo); SMPL is Y up and faces
# +Z (converted by the retargeter). Lengths in metres, angles in degrees (converted on reading),
# weights per metre of position error or per radian of orientation error.

robot:
  mjcf: kinema_humanoid.xml   # relative to this file; --robot PATH or --set robot.mjcf=PATH
  root_body: pelvis           # the body with the free joint (checked against the model)

# targets: SMPL joint -> the robot body that follows it. Keys are SMPL joint names (pelvis,
# left_hip, right_hip, spine1, left_knee, right_knee, spine2, left_ankle, right_ankle, spine3,
# left_foot, right_foot, neck, left_collar, right_collar, head, left_shoulder, right_shoulder,
# left_elbow, right_elbow, left_wrist, right_wrist); joints left out are not tracked.
#   body               robot body name (required)
#   position_offset    [x, y, z] m, body frame: the point of the body that follows the joint
#   rotation_offset    [x, y, z] degrees, XYZ Euler, body frame: extra rotation of the target
#   position_weight    1/m (default 1; 0 = position not tracked)
#   orientation_weight 1/rad (default 0 = orientation not tracked)
# A target orientation is the human joint's rotation away from SMPL's rest pose applied to the
# body's orientation in the robot's rest pose (rest_pose below): SMPL's global joint rotation
# is the orientation of the segment after the joint (the knee's is the shin's).
targets:
  pelvis:         {body: pelvis, position_weight: 1.0, orientation_weight: 0.5}
  left_hip:       {body: left_thigh, position_weight: 0.5}
  right_hip:      {body: right_thigh, position_weight: 0.5}
  left_knee:      {body: left_shin, position_weight: 1.0, orientation_weight: 0.1}
  right_knee:     {body: right_shin, position_weight: 1.0, orientation_weight: 0.1}
  left_ankle:     {body: left_foot, position_weight: 1.0, orientation_weight: 0.2}
  right_ankle:    {body: right_foot, position_weight: 1.0, orientation_weight: 0.2}
  left_foot:      {body: left_foot, position_offset: [0.10, 0, -0.04], position_weight: 0.3}
  right_foot:     {body: right_foot, position_offset: [0.10, 0, -0.04], position_weight: 0.3}
  spine3:         {body: torso, position_offset: [0, 0, 0.20], position_weight: 0.3,
                   orientation_weight: 0.5}
  head:           {body: head, position_weight: 0.3, orientation_weight: 0.1}
  left_shoulder:  {body: left_upper_arm, position_weight: 0.5}
  right_shoulder: {body: right_upper_arm, position_weight: 0.5}
  left_elbow:     {body: left_forearm, position_weight: 1.0, orientation_weight: 0.05}
  right_elbow:    {body: right_forearm, position_weight: 1.0, orientation_weight: 0.05}
  left_wrist:     {body: left_hand, position_weight: 1.0, orientation_weight: 0.05}
  right_wrist:    {body: right_hand, position_weight: 1.0, orientation_weight: 0.05}

# feet: the bodies whose soles are planted and kept above the ground. The sole is the bounding
# box of the body's primitive collision geoms unless given as a rectangle (all four of heel_x,
# toe_x, half_width, bottom_z; sole_y optional), in world-parallel axes as the robot stands in
# its rest pose, relative to the body origin, m.
feet:
  left:  {body: left_foot}                  # the sole box: heel -0.06, toe 0.14, 0.09 wide, -0.06
  right: {body: right_foot, heel_x: -0.06, toe_x: 0.14, half_width: 0.045, bottom_z: -0.06}

# rest_pose: the robot pose matching SMPL's rest pose (a T-pose facing +X), joint name ->
# degrees; joints left out are at 0. This robot's zero pose has the arms down.
rest_pose:
  left_shoulder_roll_joint: 90
  right_shoulder_roll_joint: -90

# initial_pose: where each stream starts (and what the posture term pulls towards): the MJCF's
# qpos0, then the keyframe if named, then root_height (m) and joints (degrees) if given.
initial_pose:
  keyframe: stand
  # root_height: 0.70808
  # joints: {left_knee_joint: 23}

# scale: human -> robot, per limb: legs (and the root's path), arms, spine (torso, neck, head,
# collars, shoulders). Each is a number, or auto: the robot's rest-pose length over the human's
# (measured on each stream's first frame). global, if a number, replaces every auto.
scale:
  global: auto
  legs: auto
  arms: auto
  spine: auto

# bone_correction, 0..1: how much of the remaining difference in proportions (hip and shoulder
# width, torso length) is corrected, rotated with the human; 1 gives the targets the robot's
# proportions, 0 leaves the scaled human's joint positions.
bone_correction: 1.0
human_ankle_height: 0.07   # m, SMPL ankle above the floor when standing (sets the height offset)
height_offset: auto        # m added to every target's z, or auto (standing maps to standing)
align_heading: true        # turn each stream so its first frame faces +X
recenter: true             # move each stream so its first frame's pelvis is above x = y = 0

# contact: planted-foot detection on the human (heel = SMPL ankle, toe = SMPL foot joint):
# planted when lower than *_height_on and slower than speed_on, released when higher than
# *_height_off or faster than speed_off. A planted part's sole corners are held on the ground
# where they landed (turning with the human foot, about the planted part: a pivot); every sole
# corner is kept above it, and a foot in swing above swing_clearance.
contact:
  enabled: true
  human_floor: 0.0       # m, the human's ground height (Y)
  heel_height_on: 0.10   # m
  heel_height_off: 0.13  # m
  toe_height_on: 0.07    # m
  toe_height_off: 0.09   # m
  speed_on: 0.40         # m/s
  speed_off: 0.70        # m/s
  ground_height: 0.0     # m, the robot's ground (world z)
  plant_weight: 30.0     # 1/m, planted sole corners
  ground_weight: 30.0    # 1/m, sole corners below the ground
  swing_clearance: 0.04  # m, lowest sole corner of a foot in swing (ramped up after lift-off):
                         # the scaled human swing skims the floor, and at 0 a swinging foot
                         # brushing it counts as sliding in contact
  swing_ramp_s: 0.1      # s
  foot_separation: 0.12  # m, least distance between the feet's origins across the heading
                         # (the soles are 0.09 wide, so narrower steps brush them); a planted
                         # foot that lands or pivots closer is moved out, a swing held
  sole_clearance: 0.01   # m, least gap between the soles' footprints, kept the same way (a toe
                         # pivoting round next to the other foot meets it)
  contact_distance: 0.01 # m: a sole corner this close to the ground touches it (the sim's
                         # foot_contact_distance_m): a foot with nothing planted keeps touching
                         # corners where they are until they rise, and one that touches when its
                         # human foot plants is planted there (take-offs and landings do not slide)

solver:
  iterations: 6               # Gauss-Newton iterations per frame (warm-started)
  first_frame_iterations: 60  # on a stream's first frame
  tolerance: 1.0e-5           # rad or m: stop when no dof moves more than this
  damping: 1.0e-4             # Levenberg-Marquardt damping
  max_step: 0.3               # rad or m per dof and iteration (trust region)
  velocity_weight: 0.02       # 1/rad, |q - q_prev| per frame (joints)
  acceleration_weight: 0.05   # 1/rad, |q - 2 q_prev + q_prev2| (joints)
  root_velocity_weight: 0.0   # the same for the floating base (1/m, 1/rad)
  root_acceleration_weight: 0.0
  posture_weight: 0.01        # 1/rad, towards the initial pose (resolves redundancy)
  qp_iterations: 30           # projected-Newton iterations of the box QP
  max_joint_speed: 25.0       # rad/s, a bound of the step from the previous frame
  max_joint_acceleration: 900.0  # rad/s², the same (.inf: no bound)

# self_collision: collision-geom pairs of bodies that must not touch (bodies min_tree_distance
# or more apart in the tree, as the sim's self-collision check counts them) are kept clearance
# apart inside the solve: rows like the ground's for the max_rows pairs closer than activation,
# found with MuJoCo's narrow phase on a frame's first iteration, every refresh_iterations after,
# and, when a pair came close unwatched, in up to repair_iterations more. Two planted feet are
# kept apart by contact.sole_clearance instead.
self_collision:
  enabled: true
  clearance: 0.005         # m
  activation: 0.03         # m
  weight: 30.0             # 1/m, a pair closer than the clearance
  max_rows: 16
  refresh_iterations: 6
  repair_iterations: 3
  min_tree_distance: 2     # 1 = parent and child
  exclude: []              # more body pairs that may touch: [[body_a, body_b], ...]

# balance: keeps the zero-moment point the motion needs inside the feet. This robot's legs are
# 42 % of its mass (a human's: ~32 %), so a generated walk retargeted as it is needs a ZMP well
# outside the stance foot at each step, which the sim's zmp check fails.
# Each frame is retargeted at once, and again preview_frames later with the pelvis and upper body
# shifted by the linear inverted pendulum's correction. The output is
# preview_frames late; the launch files have the generation node publish that far ahead
# (generation.publish_lead_frames) so that no delay shows.
balance:
  enabled: true
  preview_frames: 6        # frames a frame waits for (its correction looks 6 frames ahead)
  history_frames: 40       # past frames that still shape a correction
  acceleration_frames: 2   # centre-of-mass acceleration averaged over +-2 frames
  gain: 1.0                # correction applied, per metre the pendulum asks for
  contact_height: 0.005    # m: a sole corner this close to the ground supports
  max_shift: 0.12          # m: the largest shift of the body

# node: the streaming node (kinema_retarget run); ignored by batch and metrics. The defaults.
node:
  input_endpoints: ["ipc:///tmp/kinema/generation.pub"]  # connect: motion/smpl publishers
  pub_endpoint: "ipc:///tmp/kinema/retarget.pub"  # bind: robot/description, robot/frame, status
  allow_remote: false         # permit binding a non-loopback tcp address
  mode: reliable              # reliable: every frame; latest: only the newest per stream
  receive_hwm: 1000           # messages queued on input before newer ones are lost
  send_hwm: 1000              # messages queued per subscriber
  stream_timeout_s: 2.0       # s: a stream idle this long ends ("producer lost")
  max_streams: 16             # streams served at once; frames of more are dropped, counted
  description_period_s: 1.0   # s between re-publications of robot/description
  heartbeat_period_s: 1.0     # s between retarget/status heartbeats
