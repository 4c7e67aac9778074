# Retargeting config of the Unitree H1 (19 DoF, MuJoCo Menagerie model, loads in MuJoCo 2.2.2 as
# it is: h1.xml beside this file). The keys are documented in
# assets/robots/kinema_humanoid/retarget.yaml; this file only says what differs for this robot.
#
#   kinema_retarget --config assets/robots/unitree_h1/retarget.yaml run

robot:
  mjcf: h1.xml   # relative to this file; --robot PATH or --set robot.mjcf=PATH
  root_body: pelvis

targets:
  # SMPL's pelvis joint is about 0.09 m above its hips; this pelvis's origin is 0.17 m above
  # them. The torso joint only yaws, so the pelvis also carries the chest's lean: its own
  # orientation counts less than the template's.
  pelvis:         {body: pelvis, position_offset: [0, 0, -0.09], position_weight: 1.0,
                   orientation_weight: 0.3}
  # The hip: where the roll and pitch axes cross (the roll link's origin); it moves only with
  # the hip yaw.
  left_hip:       {body: left_hip_roll_link, position_weight: 0.5}
  right_hip:      {body: right_hip_roll_link, position_weight: 0.5}
  left_knee:      {body: left_knee_link, position_weight: 1.0, orientation_weight: 0.1}
  right_knee:     {body: right_knee_link, position_weight: 1.0, orientation_weight: 0.1}
  left_ankle:     {body: left_ankle_link, position_weight: 1.0, orientation_weight: 0.2}
  right_ankle:    {body: right_ankle_link, position_weight: 1.0, orientation_weight: 0.2}
  # No toe body: a point near the front of the foot (the toe capsule is at +0.14 m, the sole
  # 0.07 m below the ankle).
  left_foot:      {body: left_ankle_link, position_offset: [0.12, 0, -0.05], position_weight: 0.3}
  right_foot:     {body: right_ankle_link, position_offset: [0.12, 0, -0.05], position_weight: 0.3}
  # The torso joint is at the pelvis; the shoulders are 0.44 m above it.
  spine3:         {body: torso_link, position_offset: [0, 0, 0.32], position_weight: 0.3,
                   orientation_weight: 0.5}
  # No head body: the head capsule and helmet are part of torso_link.
  head:           {body: torso_link, position_offset: [0.05, 0, 0.64], position_weight: 0.3}
  left_shoulder:  {body: left_shoulder_roll_link, position_weight: 0.5}
  right_shoulder: {body: right_shoulder_roll_link, position_weight: 0.5}
  left_elbow:     {body: left_elbow_link, position_weight: 1.0, orientation_weight: 0.05}
  right_elbow:    {body: right_elbow_link, position_weight: 1.0, orientation_weight: 0.05}
  # No wrist bodies: the centre of the hand sphere at the end of the forearm.
  left_wrist:     {body: left_elbow_link, position_offset: [0.28, 0, -0.015],
                   position_weight: 1.0, orientation_weight: 0.05}
  right_wrist:    {body: right_elbow_link, position_offset: [0.28, 0, -0.015],
                   position_weight: 1.0, orientation_weight: 0.05}

# The soles where the foot touches the ground: the heel capsule's rear end and the toe capsule
# across the front, 0.07 m below the ankle. The foot stands on a narrow triangle (one point at
# the heel, the 6 cm toe bar), which a sole rectangle cannot be: a narrow strip along the foot's
# middle, inside that triangle, so that the balance filter counts on no support that is not
# there.
feet:
  left:  {body: left_ankle_link, heel_x: -0.035, toe_x: 0.14, half_width: 0.005, bottom_z: -0.07}
  right: {body: right_ankle_link, heel_x: -0.035, toe_x: 0.14, half_width: 0.005, bottom_z: -0.07}

# The H1's zero pose has the arms hanging down with the elbows bent 90 degrees (the forearms
# point forward); SMPL's rest pose is a T-pose with straight arms. Its legs slope back too (the
# ankles behind the pelvis by a tenth of the leg's length): with straight vertical legs here, a
# standing person would put the robot's feet that far ahead of its body and its centre of mass
# over its heels.
rest_pose:
  left_shoulder_roll: 90
  right_shoulder_roll: -90
  left_elbow: 90
  right_elbow: 90
  left_hip_pitch: 5
  right_hip_pitch: 5
  left_ankle: -5
  right_ankle: -5

# Start standing with bent knees (the zero pose has straight, singular legs), the feet on the
# ground (root height measured), the forearms lowered.
initial_pose:
  joints:
    left_hip_pitch: -11.5
    left_knee: 23
    left_ankle: -11.5
    right_hip_pitch: -11.5
    right_knee: 23
    right_ankle: -11.5
    left_elbow: 73
    right_elbow: 73

# A foot in swing keeps its sole this high: a swing that skims the floor counts as a foot
# sliding in contact in the sim's check.
contact:
  swing_clearance: 0.02

# A 1.8 m robot replays a person's jumps at about their own size, on feet much smaller than a
# person's: the balance filter keeps the zero-moment point the motion needs nearer the feet. On
# supports this narrow its full correction overshoots: half of it.
balance:
  enabled: true
  gain: 0.5

# The hips are as wide as the shoulders, so the hands hang right beside the thighs. The solve
# keeps them apart with soft rows, which a fast swing past the thigh pushes into: a wider
# clearance than the default leaves room for that.
self_collision:
  clearance: 0.01
