# The shipped MJCF hand dexkin_shadow_like (src/dexkin/data/hands/dexkin_shadow_like.xml: five
# fingers in the Shadow Dexterous Hand's layout, 22 joints of which 18 independent: each finger's
# distal joint j1 follows its middle joint j2 by an <equality joint>; written for dexkin from
# Shadow's published overall dimensions, the rest chosen; docs/hands.md section 11) holds an
# ellipsoid in front of the palm, read from the MJCF file by MuJoCo (type: mjcf).
#
# Palm frame: z up along the fingers, x out of the palm's front, y towards the first finger (ff).
# The ellipsoid has semi-axes 2.8, 6 and 2.5 cm along the palm's x, y and z, centred at
# (4, 0, 2) cm.  The four fingers touch it from above where its normal is along the gradient at
# (sin 0.4, ., cos 0.4) in the slice y = y_finger, the thumb from below at (-sin 0.6, ., -cos 0.6)
# in the slice y = 2 cm.  theta is over each finger's independent joints (ff, mf, rf: j4, j3, j2;
# lf: j5, j4, j3, j2; th: thj5..thj1), found by position inverse kinematics of each fingertip
# sphere's centre (the contact point plus the 1 cm radius along the outward normal), the solution
# farthest from the joint limits, as in docs/hands.md section 10; eta is located from the poses
# (each fingertip body's collision sphere on the ellipsoid).  Point contacts with friction.
name: five-finger MJCF hand (dexkin_shadow_like), ellipsoid
description: shipped five-finger MJCF hand of Shadow's layout with coupled distal joints, four fingers over and the thumb under an ellipsoid
units: m
object:
  surface: {type: ellipsoid, semi_axes: [0.028, 0.06, 0.025]}
  pose: {position: [0.04, 0.0, 0.02]}
fingers:
  - {name: ff, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: fftip,
     theta: [-0.051875047579023656, 0.2631229697732404, 0.818747579506666]}
  - {name: mf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: mftip,
     theta: [-0.01442453087272684, 0.2973649617003924, 0.7338934597939653]}
  - {name: rf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: rftip,
     theta: [0.014424530872726845, 0.2973649617149929, 0.7338934597730509]}
  - {name: lf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: lftip,
     theta: [0.0907140039048422, 0.028715175005021607, 0.24328995662852543, 0.8273450253774166]}
  - {name: th, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: thtip,
     theta: [-0.4389361233744737, 0.8361061241636619, -0.04096952899267908, 0.2854707832301736,
             1.261625557807171]}
contacts:
  - {finger: ff, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: mf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: rf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: lf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: th, model: point_with_friction, friction: {mu: 0.7}}
