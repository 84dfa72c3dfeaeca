# The shipped MJCF hand dexkin_allegro_like (src/dexkin/data/hands/dexkin_allegro_like.xml: 16
# joints in Allegro's layout, written for dexkin with the dimensions of four_finger_16dof.urdf;
# docs/hands.md) holds a cylinder of radius 3 cm lying across the front of the palm: the grasp of
# hand_four_finger_cylinder.yaml, with the fingers read from the MJCF file by MuJoCo
# (type: mjcf, docs/scenarios.md section 5) instead of from the URDF.  The two analyses agree to
# 1e-12 (tests/app/test_scenario_mjcf.py).
#
# Palm frame: z up along the fingers, x out of the palm's front, y towards the index finger.  The
# cylinder's axis is the palm's y axis through (5.5, 0, 2) cm.  Index, middle and ring fingers
# touch it from above, the thumb from below; theta as in hand_four_finger_cylinder.yaml (over each
# finger's four joints, base to tip); eta is located from the poses (each fingertip body's
# collision sphere on the cylinder).  Point contacts with friction.
name: four-finger MJCF hand (dexkin_allegro_like), cylinder
description: shipped 16-joint MJCF hand, three fingers over and the thumb under a cylinder
units: m
object:
  surface: {type: cylinder, radius: 0.03, half_length: 0.08}
  pose: {position: [0.055, 0.0, 0.02], rotation: {rpy: [-1.5707963267948966, 0, 0]}}
fingers:
  - {name: index, type: mjcf, mjcf: "dexkin:dexkin_allegro_like", base_body: palm,
     tip_body: index_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: middle, type: mjcf, mjcf: "dexkin:dexkin_allegro_like", base_body: palm,
     tip_body: middle_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: ring, type: mjcf, mjcf: "dexkin:dexkin_allegro_like", base_body: palm,
     tip_body: ring_tip,
     theta: [0.0, 0.28497924319080653, 1.0410982575363594, 1.0280755819223084]}
  - {name: thumb, type: mjcf, mjcf: "dexkin:dexkin_allegro_like", base_body: palm,
     tip_body: thumb_tip,
     theta: [0.0, 0.024393042906608677, 1.4462071488028985, 1.4813430838620405]}
contacts:
  - {finger: index, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: middle, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: ring, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: thumb, model: point_with_friction, friction: {mu: 0.7}}
