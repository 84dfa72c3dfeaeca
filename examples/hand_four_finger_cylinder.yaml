# The shipped four-finger, 16-joint hand (dexkin:four_finger_16dof) holds a cylinder of radius
# 3 cm lying across the front of the palm.
#
# Palm frame (see the URDF): z up along the fingers, x out of the palm's front, y towards the
# index finger.  The cylinder's axis is the palm's y axis through (5.5, 0, 2) cm (its own z axis
# is turned onto the palm's y axis by rpy [-pi/2, 0, 0]).  Index, middle and ring fingers touch
# it from above where its normal is (sin 0.4, 0, cos 0.4); the thumb, mounted low on the palm,
# touches it from below where the normal is (-sin 0.6, 0, -cos 0.6), at y = 2 cm.  theta comes
# from position inverse kinematics of each fingertip-sphere centre (docs/hands.md, appendix);
# eta is located from the poses.  Point contacts with friction.
name: four-finger hand (URDF), cylinder
description: shipped 16-joint hand, three fingers over and the thumb under a cylinder
units: m
object:
  surface: {type: cylinder, radius: 0.03, half_length: 0.08}
  pose: {position: [0.055, 0.0, 0.02], rotation: {rpy: [-1.5707963267948966, 0, 0]}}
fingers:
  - {name: index, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: index_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: middle, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: middle_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: ring, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: ring_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: thumb, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: thumb_tip,
     theta: [0.0, 0.024393042906608677, 1.4462071488028985, 1.4813430838620405]}
contacts:
  - {finger: index, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: middle, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: ring, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: thumb, model: point_with_friction, friction: {mu: 0.7}}
