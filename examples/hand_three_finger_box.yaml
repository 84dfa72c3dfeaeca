# The shipped three-finger hand (src/dexkin/data/hands/three_finger.urdf) holds the shipped
# rounded box (examples/meshes/rounded_box.ply: 5 x 3.5 x 2.5 cm, edges rounded with radius
# 6 mm; docs/meshes.md) standing on its 2.5 cm side, centred 9.5 cm above the palm.  Soft-finger
# contacts on its flat faces: f1 on the +x face, f2 and f3 on the +y and -y faces, 1.01 cm behind
# the box's centre (the fingers' 120 deg azimuths, where their rays leave the box).
#
# The contacts are placed by object_point (points of the box's faces); dexkin puts each on the
# surface fitted to the mesh (1.6e-6 and 3.4e-6 m away: the fitted surface's deviation from the flat
# faces) on the chart anchored there.  How theta and eta were made: for each finger, the fitted
# surface's point p and outward normal n at object_point (MeshSurface.chart_at); theta by
# position inverse kinematics (scipy least_squares, from hand_three_finger_sphere.yaml's theta)
# placing the fingertip sphere's centre at p + 1 cm n; alpha_f the fingertip sphere's chart point
# at p and psi the angle of its tangent axes from the object chart's (conventions §4), to full
# precision, so that closure holds to 1e-14.
name: three-finger hand (URDF), rounded box mesh
description: shipped three-finger URDF hand, soft-finger contacts on three faces of the rounded box
units: m
object:
  surface: {type: mesh, file: meshes/rounded_box.ply}
  pose: {position: [0, 0, 0.095]}
fingers:
  - {name: f1, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f1_tip, theta: [-5.04213484364225e-17, 0.007161883682134149, 1.0399986500475564]}
  - {name: f2, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f2_tip, theta: [-0.05909408740740526, 0.13786788601880315, 0.8912478868045768]}
  - {name: f3, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f3_tip, theta: [0.0590940874074279, 0.13786788601835884, 0.89124788680609]}
contacts:
  - {finger: f1, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [0.025, 0.0, 0.0],
     eta: {alpha_f: [-6.946196964723965e-17, -1.0471605337296905], psi: -8.103948138456942e-17}}
  - {finger: f2, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [-0.0101, 0.0175, 0.0],
     eta: {alpha_f: [0.5253610281444295, -0.994812132859229], psi: 3.073273690729731}}
  - {finger: f3, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [-0.0101, -0.0175, 0.0],
     eta: {alpha_f: [-0.5253610281446595, -0.9948121328641606], psi: 0.06831896285815366}}
