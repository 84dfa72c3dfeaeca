# The shipped three-finger hand (src/dexkin/data/hands/three_finger.urdf) holds a ball of radius
# 2.5 cm with its spherical fingertips (radius 1 cm).
#
# The fingers are read from the URDF (type: urdf): the chain from the palm link to each fingertip
# link.  The URDF file is named relative to this scenario file.  Each fingertip surface is the
# fingertip link's collision sphere (its frame turned so that the chart's poles lie on the
# flexion axis, away from the pad).  The ball is centred on the palm axis 9.5 cm above the palm
# and touched on its equator, facing each finger, so the grasp is symmetric.  theta was found by
# position inverse kinematics of each fingertip-sphere centre (docs/hands.md, appendix); the
# contact coordinates eta are located from the poses, and closure is checked.
#
# Unlike hand_three_finger_sphere.yaml (soft fingers: pure rolling, 3 instantaneous motions) the
# contacts are hard points with friction: the fingertips roll and may spin, so the grasp has 6
# instantaneous motions and reaches object pose and contact points together through Lie
# brackets.  Plan with the general planner:
#     dexkin plan examples/hand_three_finger_rolling.yaml --goal examples/goals/three_finger_rolling.yaml --out plan.npz
name: three-finger hand (URDF), sphere, hard fingertips
description: shipped three-finger URDF hand, hard point contacts with friction on the equator of a ball (general planner)
units: m
object:
  surface: {type: sphere, radius: 0.025}
  pose: {position: [0, 0, 0.095]}
fingers:
  - {name: f1, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f1_tip, theta: [0.0, 0.0071946824456383, 1.0399655114524697]}
  - {name: f2, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f2_tip, theta: [0.0, 0.007194682445643511, 1.0399655114524649]}
  - {name: f3, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f3_tip, theta: [0.0, 0.007194682445642891, 1.0399655114524657]}
contacts:                       # eta located from the poses (no eta given)
  - {finger: f1, model: point_with_friction, friction: {mu: 0.8}}
  - {finger: f2, model: point_with_friction, friction: {mu: 0.8}}
  - {finger: f3, model: point_with_friction, friction: {mu: 0.8}}
