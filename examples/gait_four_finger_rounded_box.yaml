# The shipped four-finger, 16-joint hand (dexkin:four_finger_16dof) holds the shipped rounded box
# (examples/meshes/rounded_box.ply: 5 x 3.5 x 2.5 cm, edges rounded with radius 6 mm;
# docs/meshes.md) with its four spherical fingertips (radius 1.2 cm): the scenario of a gait step
# on a mesh object (docs/gaiting.md).
#
# The box is centred at (6, 0, 3) cm in the palm frame (z up along the fingers, x out of the
# palm's front, y towards the index finger): its 3.5 cm side (box y) vertical, its 5 cm side
# (box x) along the palm's y turned 0.4 rad about z, i.e. box axes x -> (-0.389, 0.921, 0),
# y -> (0, 0, 1), z -> (0.921, 0.389, 0).  The index and ring fingers touch its +x and -x faces
# 1.1 cm above the centre (box points (+-2.5, 1.1, 0) cm), the middle finger its top face
# (box (0, 1.75, 0) cm) and the thumb its bottom face (box (0, -1.75, 0) cm): two opposed pairs,
# so that any three of the four contacts are force closure by themselves (each finger can be
# lifted while the others hold the box).  The turn about z keeps the index and ring fingertip
# points 0.45 rad from the poles of the fingertip charts; the height keeps their distal
# phalanges clear of the faces (by 0.7 mm or more).
# theta from position inverse kinematics of each fingertip-sphere centre at the fitted surface's
# point p plus 1.2 cm times its outward normal n at the box point (MeshSurface.chart_at); eta
# located from the poses, on the charts anchored at the contact points (locate_anchored).
# Soft-finger contacts.
name: four-finger hand (URDF), rounded box mesh for finger gaiting
description: shipped 16-joint hand, four soft-finger contacts on four faces of the rounded box, any three force closure
units: m
object:
  surface: {type: mesh, file: meshes/rounded_box.ply}
  pose: {position: [0.06, 0.0, 0.03], rotation: {axis_angle: {axis: [0.4244331425436399, 0.6402563968874229, 0.6402563968874229], angle: 2.338811821357789}}}
fingers:
  - {name: index, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: index_tip,
     theta: [0.2244737411391047, 0.10856528676116299, 1.4920757883294, 1.4902659207262645]}
  - {name: middle, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: middle_tip,
     theta: [1.0101350585609226e-19, 0.1272468212994029, 1.1609467149029697, 1.1981220978066214]}
  - {name: ring, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: ring_tip,
     theta: [-0.22447374113910476, 0.4518067451722725, 1.0953030865323519, 1.1094653237952408]}
  - {name: thumb, type: urdf, urdf: "dexkin:four_finger_16dof", base_link: palm,
     tip_link: thumb_tip,
     theta: [-0.321750554396642, -0.026566930761584808, 1.1124504283259482, 1.220872849898074]}
contacts:
  - {finger: index, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: middle, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: ring, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
  - {finger: thumb, model: soft_finger, friction: {mu: 0.7, torsional: 0.005}}
