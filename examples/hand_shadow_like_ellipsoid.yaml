# The shipped MJCF hand dexkin_shadow_like (src/dexkin/data/hands/dexkin_shadow_like.xml: five
# fingers in the Shadow Dexterous Hand's layout, 22 joints of which 18 independent: each finger's
# distal joint j1 follows its middle joint j2 by an <equality joint>; written for dexkin with the
# joint positions, axes, ranges and lengths of Shadow's published description; docs/hands.md
# section 11) holds an ellipsoid in front of the palm, read from the MJCF file by MuJoCo
# (type: mjcf).
#
# Palm frame: z up along the fingers, x out of the palm's front, y towards the first finger (ff).
# The ellipsoid has semi-axes 2.6, 6 and 2.1 cm along the palm's x, y and z, centred at (3.8, 0, 2)
# cm; its own frame is turned by 90 degrees about x (its z, the axis of its chart's poles, along
# the palm's -y: no contact near a pole).  The four fingers touch it from above at the top of the
# slice y = y_finger (normal along the gradient there), the thumb from below at (-sin 0.5, ., -cos
# 0.5) in the slice y = 2 cm.  theta is over each finger's independent joints (ff, mf, rf: j4, j3,
# j2; lf: j5, j4, j3, j2; th: thj5..thj1), found by position inverse kinematics of each fingertip
# sphere's centre (the contact point plus the 1 cm radius along the outward normal), from the 3^n
# starts at 15, 50 and 85 % of each joint's range, as in docs/hands.md section 10 (position weights
# only): the solution farthest from the joint limits among those whose links without a contact
# clear the object by at least 1 mm (dexkin.planning.clearance; measured: 1.2 mm, fingers 2 mm
# apart); eta is located from the poses (each fingertip body's collision sphere on the
# ellipsoid).  Point contacts with friction.  (An earlier version, a 2.8 x 6 x 2.5 cm ellipsoid at
# (4, 0, 2) cm touched 0.4 rad from the top and 0.6 rad from the bottom by the thumb, had the
# proximal phalanges up to 9.6 mm inside the object.)
name: five-finger MJCF hand (dexkin_shadow_like), ellipsoid
description: shipped five-finger MJCF hand of Shadow's layout with coupled distal joints, four fingers over and the thumb under an ellipsoid
units: m
object:
  surface: {type: ellipsoid, semi_axes: [0.026, 0.021, 0.06]}
  pose: {position: [0.038, 0.0, 0.02], rotation: {rpy: [1.5707963267948966, 0, 0]}}
fingers:
  - {name: ff, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: fftip,
     theta: [-0.043769106525816524, 0.04677649659372103, 0.9760607704598208]}
  - {name: mf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: mftip,
     theta: [-0.0128658922488498, 0.04699786509776612, 0.9898965980441048]}
  - {name: rf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: rftip,
     theta: [-0.011923822849819509, 0.049762943472293104, 0.9089797587813527]}
  - {name: lf, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: lftip,
     theta: [0.14054636764212988, -0.09614163807464841, -0.12393776553107416, 0.8635035562759213]}
  - {name: th, type: mjcf, mjcf: "dexkin:dexkin_shadow_like", base_body: palm, tip_body: thtip,
     theta: [0.6130572489372985, 0.8355201822321562, 0.0947793661935741, 0.6877697831428189,
             1.3092012452483441]}
contacts:
  - {finger: ff, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: mf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: rf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: lf, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: th, model: point_with_friction, friction: {mu: 0.7}}
