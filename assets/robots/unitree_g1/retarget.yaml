# Retargeting config of the Unitree G1 (29 DoF; MuJoCo Menagerie model converted for MuJoCo
# 2.2.2 by kinema_robot import: g1.xml beside this file). The keys are documented in
# assets/robots/kinema_humanoid/retarget.yaml; this file only says what differs for this robot.
# Body correspondences follow the choices of public retargeters for the G1 (GMR, PHC,
# ProtoMotions, holosoma).
#
#   kinema_retarget --config assets/robots/unitree_g1/retarget.yaml run

robot:
  mjcf: g1.xml   # relative to this file; --robot PATH or --set robot.mjcf=PATH
  root_body: pelvis

targets:
  pelvis:         {body: pelvis, position_weight: 1.0, orientation_weight: 0.5}
  left_hip:       {body: left_hip_roll_link, position_weight: 0.5}
  right_hip:      {body: right_hip_roll_link, position_weight: 0.5}
  left_knee:      {body: left_knee_link, position_weight: 1.0, orientation_weight: 0.1}
  right_knee:     {body: right_knee_link, position_weight: 1.0, orientation_weight: 0.1}
  left_ankle:     {body: left_ankle_roll_link, position_weight: 1.0, orientation_weight: 0.2}
  right_ankle:    {body: right_ankle_roll_link, position_weight: 1.0, orientation_weight: 0.2}
  # No toe body: a point ahead on the foot (GMR uses +0.1 m, PHC +0.08 m; the front contact
  # spheres are at +0.12 m).
  left_foot:      {body: left_ankle_roll_link, position_offset: [0.10, 0, -0.02],
                   position_weight: 0.3}
  right_foot:     {body: right_ankle_roll_link, position_offset: [0.10, 0, -0.02],
                   position_weight: 0.3}
  spine3:         {body: torso_link, position_offset: [0, 0, 0.20], position_weight: 0.3,
                   orientation_weight: 0.5}
  # No head body: the head mesh is part of torso_link (its top is 0.487 m above the origin).
  head:           {body: torso_link, position_offset: [0, 0, 0.40], position_weight: 0.3}
  left_shoulder:  {body: left_shoulder_roll_link, position_weight: 0.5}
  right_shoulder: {body: right_shoulder_roll_link, position_weight: 0.5}
  left_elbow:     {body: left_elbow_link, position_weight: 1.0, orientation_weight: 0.05}
  right_elbow:    {body: right_elbow_link, position_weight: 1.0, orientation_weight: 0.05}
  left_wrist:     {body: left_wrist_yaw_link, position_weight: 1.0, orientation_weight: 0.05}
  right_wrist:    {body: right_wrist_yaw_link, position_weight: 1.0, orientation_weight: 0.05}

# The soles are measured from the four contact spheres of each ankle-roll link (heel -0.055,
# toe 0.125, 0.07 wide, 0.035 below the link origin).
feet:
  left:  {body: left_ankle_roll_link}
  right: {body: right_ankle_roll_link}

# A foot in swing keeps its soles 3 cm up (ramped in after lift-off): a scaled human swing skims
# the floor, and a foot within contact.contact_distance (1 cm) of it counts as touching.
contact:
  swing_clearance: 0.03

# The G1's zero pose has the arms hanging down; SMPL's rest pose is a T-pose.
rest_pose:
  left_shoulder_roll_joint: 90
  right_shoulder_roll_joint: -90

# Start standing with slightly bent knees (the zero pose has straight, singular legs), the feet
# on the ground (root height measured), the arms as in the model's "stand" keyframe.
initial_pose:
  joints:
    left_hip_pitch_joint: -11.5
    left_knee_joint: 23
    left_ankle_pitch_joint: -11.5
    right_hip_pitch_joint: -11.5
    right_knee_joint: 23
    right_ankle_pitch_joint: -11.5
    left_shoulder_roll_joint: 11.5
    right_shoulder_roll_joint: -11.5
    left_elbow_joint: 73
    right_elbow_joint: 73

# The balance filter (see the template): a generated walk retargeted as it is asks for a
# zero-moment point outside the stance foot at many steps on this robot too. A gain below 1:
# the AMASS sample's quick weight shifts are overcorrected at 1.
balance:
  enabled: true
  gain: 0.7
