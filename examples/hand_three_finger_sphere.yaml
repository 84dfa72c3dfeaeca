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
name: three-finger hand (URDF), sphere
description: shipped three-finger URDF hand, soft-finger contacts on the equator of a ball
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
  - {finger: f1, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
  - {finger: f2, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
  - {finger: f3, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
