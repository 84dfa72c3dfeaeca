# The shipped MJCF hand dexkin_leap_like (src/dexkin/data/hands/dexkin_leap_like.xml: 16 joints
# in LEAP Hand's layout, fingers with LEAP's universal MCP joint, abduction after flexion; written
# for dexkin with the joint positions, axes and ranges of LEAP's published description;
# docs/hands.md section 11) holds a cylinder of radius 3.5 cm lying across the front of the
# palm, read from the MJCF file by MuJoCo (type: mjcf).
#
# Palm frame: z up along the fingers, x out of the palm's front, y towards the index finger.  The
# cylinder's axis is the palm's y axis through (6, 0, 2) cm.  Index, middle and ring fingers touch
# it from above where its normal is (sin 0.4, 0, cos 0.4), in the finger's plane y = y_finger, the
# thumb from below where it is (-sin 0.2, 0, -cos 0.2), at y = 2.5 cm.  theta (each finger's four
# joints, base to tip: MCP flexion, MCP abduction, PIP, DIP; the thumb's: thumb_swing, thumb_mcp,
# thumb_pip, thumb_dip) is found by position inverse kinematics of each fingertip sphere's centre
# (the contact point plus the 1.3 cm radius along the outward normal), from the 4^4 starts at 15,
# 38, 62 and 85 % of each joint's range, as in docs/hands.md section 10 (position weights only):
# the solution farthest from the joint limits among those whose links clear the object by at least
# 1 mm (dexkin.planning.clearance, every capsule but the fingertip sphere; measured: 1.5 mm,
# fingers 19 mm apart); eta is located from the poses (each fingertip body's collision sphere on
# the cylinder).  Point contacts with friction.  (An earlier version, with the cylinder 1 cm higher
# and the thumb at 0.6 rad, had the fingers' phalanges up to 3.8 mm inside the cylinder.)
name: four-finger MJCF hand (dexkin_leap_like), cylinder
description: shipped 16-joint MJCF hand of LEAP's layout, three fingers over and the thumb under a cylinder
units: m
object:
  surface: {type: cylinder, radius: 0.035, half_length: 0.09}
  pose: {position: [0.06, 0.0, 0.02], rotation: {rpy: [-1.5707963267948966, 0, 0]}}
fingers:
  - {name: index, type: mjcf, mjcf: "dexkin:dexkin_leap_like", base_body: palm,
     tip_body: index_tip,
     theta: [0.39918314590026577, 0.0, 0.33419905503313074, 1.1638244060527785]}
  - {name: middle, type: mjcf, mjcf: "dexkin:dexkin_leap_like", base_body: palm,
     tip_body: middle_tip,
     theta: [0.39918314590026577, 0.0, 0.33419905503313074, 1.1638244060527785]}
  - {name: ring, type: mjcf, mjcf: "dexkin:dexkin_leap_like", base_body: palm,
     tip_body: ring_tip,
     theta: [0.39918314590026577, 0.0, 0.33419905503313074, 1.1638244060527785]}
  - {name: thumb, type: mjcf, mjcf: "dexkin:dexkin_leap_like", base_body: palm,
     tip_body: thumb_tip,
     theta: [0.8142912416175091, 0.6960763875727238, 0.7989239889538994, 1.6643271123105872]}
contacts:
  - {finger: index, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: middle, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: ring, model: point_with_friction, friction: {mu: 0.7}}
  - {finger: thumb, model: point_with_friction, friction: {mu: 0.7}}
