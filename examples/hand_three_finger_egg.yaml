# The shipped three-finger hand (src/dexkin/data/hands/three_finger.urdf) holds the shipped egg
# mesh (examples/meshes/egg.ply: 4.2 cm wide, 5.6 cm long; docs/meshes.md) with its spherical
# fingertips (radius 1 cm), soft-finger contacts on the egg's widest circle, facing each finger.
#
# The egg stands on its axis, its widest circle (z = 4 mm in the egg's frame) 9.5 cm above the
# palm, as the ball of hand_three_finger_sphere.yaml.  The contacts are placed by object_point:
# the points of the exact egg's widest circle at the fingers' azimuths (0, 120, 240 deg); dexkin
# puts each on the surface fitted to the mesh (1.6e-9 m away) on the chart anchored there.  How
# theta and eta were made: for each finger, the fitted surface's point p and outward normal n at
# object_point (MeshSurface.chart_at); theta by position inverse kinematics (scipy least_squares,
# from hand_three_finger_sphere.yaml's theta) placing the fingertip sphere's centre at p + 1 cm n;
# alpha_f the fingertip sphere's chart point at p and psi the angle of its tangent axes from the
# object chart's (conventions §4), to full precision, so that closure holds to 1e-14.
name: three-finger hand (URDF), egg mesh
description: shipped three-finger URDF hand, soft-finger contacts on the widest circle of the egg
units: m
object:
  surface: {type: mesh, file: meshes/egg.ply}
  pose: {position: [0, 0, 0.091]}
fingers:
  - {name: f1, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f1_tip, theta: [2.4632017587234213e-10, 0.08963204531524402, 0.9517637012473733]}
  - {name: f2, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f2_tip, theta: [4.048579729059176e-10, 0.08963207639098054, 0.951763618297095]}
  - {name: f3, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f3_tip, theta: [8.805457658652353e-11, 0.08963207639178024, 0.9517636182945148]}
contacts:
  - {finger: f1, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [0.021, 0.0, 0.004],
     eta: {alpha_f: [-2.0937221134567214e-09, -1.0414027952402787], psi: 2.4632014494241557e-10}}
  - {finger: f2, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [-0.0105, 0.018186533479473, 0.004],
     eta: {alpha_f: [-3.4412884247064147e-09, -1.041402578180596], psi: -3.141588678998668}}
  - {finger: f3, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     object_point: [-0.0105, -0.018186533479473, 0.004],
     eta: {alpha_f: [-7.484717608967114e-10, -1.0414025781730283], psi: -3.974094861963057e-06}}
