# compliance_preload_three_finger_sphere.yaml (the shipped three-finger URDF hand squeezing a
# ball of radius 2.5 cm by 1 N per finger, soft-finger springs, spread/close/curl synergies) with
# the synergy reference and the external wrench of compliance_three_finger_sphere.yaml: besides
# the loaded stiffness, `dexkin analyze` reports the responses to them with the geometric terms
# (compliance.loaded_response; docs/compliance.md "Geometric stiffness of a loaded grasp"), next
# to the responses without them (compliance.synergy_response, external_wrench_response).
name: three-finger hand (URDF), sphere, compliant with synergies, squeezed, responses
description: the squeezed compliance example's responses to a synergy reference and an external wrench, with the geometric terms
units: m
object:
  surface: {type: sphere, radius: 0.025}
  pose: {position: [0, 0, 0.095]}
fingers:
  - {name: f1, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f1_tip, theta: [0.0, 0.0071946824456383, 1.0399655114524697]}
  - {name: f2, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f2_tip, theta: [0.0, 0.007194682445643511, 1.0399655114524649]}
  - {name: f3, type: urdf, urdf: ../src/dexkin/data/hands/three_finger.urdf, base_link: palm,
     tip_link: f3_tip, theta: [0.0, 0.007194682445642891, 1.0399655114524657]}
contacts:                       # eta located from the poses (no eta given)
  - {finger: f1, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
  - {finger: f2, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
  - {finger: f3, model: soft_finger, friction: {mu: 0.8, torsional: 0.004}}
compliance:
  contact_stiffness:            # per contact: v_x, v_y, v_z, w_z (contact frame)
    - [800, 800, 1500, 0.01]
    - [800, 800, 1500, 0.01]
    - [800, 800, 1500, 0.01]
  joint_stiffness: 2.0          # every joint (or one value per joint: 9)
  synergies:
    matrix:                     # 9 joints (f1, f2, f3: abduction, proximal, distal) x 3
      - [1, 0, 0]
      - [0, 1, 0]
      - [0, 1, 1]
      - [1, 0, 0]
      - [0, 1, 0]
      - [0, 1, 1]
      - [1, 0, 0]
      - [0, 1, 0]
      - [0, 1, 1]
    stiffness: [5.0, 5.0, 5.0]
  # lambda_0 (contact frames): 1 N along each normal; analyze adds compliance.loaded_stiffness
  # and compliance.loaded_response
  contact_preload: [0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0]
  synergy_reference: [0, 0.02, 0]    # close by 0.02 rad
  external_wrench: [0, 0, -0.5, 0, 0, 0]
