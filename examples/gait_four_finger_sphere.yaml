# The shipped four-finger, 16-joint hand (dexkin:four_finger_16dof) holds a ball of radius 3 cm
# with its four spherical fingertips (radius 1.2 cm): the scenario of a gait step
# (docs/gaiting.md).
#
# The ball is centred at (6, 0, 3) cm in the palm frame (z up along the fingers, x out of the
# palm's front, y towards the index finger).  The index and ring fingers touch it on its upper
# sides (outward normals ∝ (0.25, ±0.8, 0.3)), the middle finger on top (∝ (0.3, 0, 0.95)) and
# the thumb underneath (∝ (−0.3, 0, −0.95)), so that any three of the four contacts are force
# closure by themselves: each finger can be lifted while the others hold the ball.  (The
# fingertip points touched stay 0.36 rad or more from the poles of the fingertip charts.)
# theta from position inverse kinematics of each fingertip-sphere centre at the ball's centre
# plus (3 + 1.2) cm times the normal; eta located from the poses.  Soft-finger contacts.
name: four-finger hand (URDF), ball for finger gaiting
description: shipped 16-joint hand, four soft-finger contacts on a ball, any three force closure
units: m
object:
  surface: {type: sphere, radius: 0.03}
  pose: {position: [0.06, 0.0, 0.03]}
fingers:
  - {name: index, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: index_tip,
     theta: [0.12964769979645138, 0.4003065033653444, 1.1173448735614975, 1.140744203345744]}
  - {name: middle, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: middle_tip,
     theta: [0.0, 0.27320728129927496, 0.8852425116046729, 0.9527158505721915]}
  - {name: ring, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: ring_tip,
     theta: [-0.12964769979645138, 0.4003065033653444, 1.1173448735614975, 1.140744203345744]}
  - {name: thumb, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: thumb_tip,
     theta: [-0.39963610263695926, -0.09743868484372832, 1.2722192550293232, 1.4089682730123951]}
contacts:
  - {finger: index, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: middle, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: ring, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: thumb, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
