# Sim node configuration for the Unitree H1 (19 DoF, MuJoCo Menagerie model, loads in MuJoCo
# 2.2.2 as it is). The keys are documented in assets/robots/unitree_g1/sim.yaml; this file only
# says what differs for this robot.
#
#   kinema_sim --config assets/robots/unitree_h1/sim.yaml validate motion.csv --out report/

robot:
  mjcf: h1.xml      # beside this file
  scene: scene.xml
  feet: [left_ankle_link, right_ankle_link]

physics:
  # Standing, the pelvis is about 1.04 m up.
  fall_min_root_height_m: 0.6
  # The H1's actuators are torque motors (their ctrlrange is the torque limit, N·m, which the
  # torque check reads), so the physics tracking needs PD gains, [kp N·m/rad, kd N·m·s/rad]:
  # kp reaches the motor's limit at 2/3 rad (38 degrees) of error, kd = kp / 40 s. Softer
  # gains track the motion worse; stiffer ones saturate the motors more often.
  pd_gains:
    "*_hip_*": [300, 7.5]         # 200 N·m motors
    "*_knee": [450, 11]           # 300 N·m
    "*_ankle": [60, 1.5]          # 40 N·m
    torso: [300, 7.5]             # 200 N·m
    "*_shoulder_*": [60, 1.5]     # 40 N·m
    "*_elbow": [27, 0.7]          # 18 N·m

render:
  camera_distance_m: 3.4         # the H1 is 1.8 m tall
  camera_height_m: 1.0
  physics_offset_m: 1.1
