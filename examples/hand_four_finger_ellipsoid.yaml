# The shipped four-finger, 16-joint hand (dexkin:four_finger_16dof) holds an ellipsoid with
# semi-axes 2.8 cm (out of the palm), 6 cm (across the palm) and 2.5 cm (up).
#
# The ellipsoid is centred at (5.5, 0, 2) cm in the palm frame; its own z axis (the chart's
# poles) is turned onto the palm's y axis by rpy [-pi/2, 0, 0], so in its own frame the
# semi-axes are [0.028, 0.025, 0.06] and the poles lie at the ends, away from the fingers.  Each
# finger touches the slice y = y_finger of the ellipsoid from above, the thumb from below at
# y = 2 cm (the same angles as the cylinder scenario); the outer fingers abduct to reach the
# narrower slices.  theta from position inverse kinematics (docs/hands.md, appendix); eta
# located from the poses.  Soft-finger contacts.
name: four-finger hand (URDF), ellipsoid
description: shipped 16-joint hand, soft-finger contacts on an ellipsoid
units: m
object:
  surface: {type: ellipsoid, semi_axes: [0.028, 0.025, 0.06]}
  pose: {position: [0.055, 0.0, 0.02], rotation: {rpy: [-1.5707963267948966, 0, 0]}}
fingers:
  - {name: index, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: index_tip,
     theta: [-0.10550249567284092, 0.31685571276575775, 1.1791666180584435, 1.2100972211204641]}
  - {name: middle, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: middle_tip,
     theta: [0.0, 0.29692678809119205, 1.087321419287689, 1.0859981821442093]}
  - {name: ring, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: ring_tip,
     theta: [0.10550249567284092, 0.31685571276575775, 1.1791666180584435, 1.2100972211204641]}
  - {name: thumb, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: thumb_tip,
     theta: [0.05323763923921671, 0.04846653599189162, 1.3884427422780605, 1.4155556843920387]}
contacts:
  - {finger: index, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: middle, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: ring, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: thumb, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
