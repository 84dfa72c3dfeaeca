# A four-fingered hand holding an ellipsoid (semi-axes 5, 3.5 and 2.5 cm) from both long sides.
#
# Each finger is a planar three-joint chain given by a standard Denavit-Hartenberg table: joint
# axes parallel to the palm's x axis, links of 4.5, 3 and 2 cm, a spherical fingertip of radius
# 8 mm centred on the last DH frame.  At theta = 0 a finger points straight up (the DH x axis,
# first column of the base rotation, is the palm's z axis) and positive angles curl it towards
# the object.  Fingers f1, f2 stand on the +y side of the palm, f3, f4 on the -y side.
#
# Every finger is given its joint angles; the object is turned by 0.1 rad about z.  The contacts
# of f1 and f4 also give eta, so closure (eq. 5) is checked against the joint angles; those of f2
# and f3 give no eta, which is then located from the poses (the fingertips touch the object: the
# last joint angle of each finger was solved for zero separation).
name: four-finger hand, ellipsoid
description: four planar RRR fingers (DH tables), point contacts with friction on an ellipsoid
units: m
object:
  surface: {type: ellipsoid, semi_axes: [0.05, 0.035, 0.025]}
  pose:
    position: [0.0, 0.0, 0.06]
    rotation: {quaternion_wxyz: [0.9987502603949663, 0, 0, 0.04997916927067833]}  # 0.1 rad about z
fingers:
  - name: f1
    type: chain
    base: {position: [0.025, 0.065, 0], rotation: {matrix: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]}}
    dh:
      convention: standard
      rows: [[0, 0, 0.045, 0], [0, 0, 0.03, 0], [0, 0, 0.02, 0]]   # [d, theta_offset, a, alpha]
      limits: [[-0.3, 1.5], [0, 1.7], [0, 1.7]]
    theta: [0.1, 0.3, 0.7846261122245398]
    surface: {type: sphere, radius: 0.008}
  - name: f2
    type: chain
    base: {position: [-0.025, 0.065, 0], rotation: {matrix: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]}}
    dh:
      convention: standard
      rows: [[0, 0, 0.045, 0], [0, 0, 0.03, 0], [0, 0, 0.02, 0]]
      limits: [[-0.3, 1.5], [0, 1.7], [0, 1.7]]
    theta: [0.12, 0.28, 0.8315589863146954]
    surface: {type: sphere, radius: 0.008}
  - name: f3
    type: chain
    base: {position: [0.025, -0.065, 0], rotation: {matrix: [[0, 0, -1], [0, 1, 0], [1, 0, 0]]}}
    dh:
      convention: standard
      rows: [[0, 0, 0.045, 0], [0, 0, 0.03, 0], [0, 0, 0.02, 0]]
      limits: [[-0.3, 1.5], [0, 1.7], [0, 1.7]]
    theta: [0.08, 0.32, 0.910369820759602]
    surface: {type: sphere, radius: 0.008}
  - name: f4
    type: chain
    base: {position: [-0.025, -0.065, 0], rotation: {matrix: [[0, 0, -1], [0, 1, 0], [1, 0, 0]]}}
    dh:
      convention: standard
      rows: [[0, 0, 0.045, 0], [0, 0, 0.03, 0], [0, 0, 0.02, 0]]
      limits: [[-0.3, 1.5], [0, 1.7], [0, 1.7]]
    theta: [0.11, 0.3, 0.7434837305419589]
    surface: {type: sphere, radius: 0.008}
contacts:
  - {name: c1, finger: f1, model: point_with_friction, friction: {mu: 0.6},
     eta: {alpha_o: [0.5996763098453398, -0.9113955154638771],
           alpha_f: [-0.26803628748784286, -1.2430459130079703], psi: -2.1191231059487925}}
  - {name: c2, finger: f2, model: point_with_friction, friction: {mu: 0.6}}
  - {name: c3, finger: f3, model: point_with_friction, friction: {mu: 0.6}}
  - {name: c4, finger: f4, model: point_with_friction, friction: {mu: 0.6},
     eta: {alpha_o: [0.6149510301825379, 2.237579586583056],
           alpha_f: [-0.26702681913439885, -1.2927285282651033], psi: -2.1335297964206106}}
