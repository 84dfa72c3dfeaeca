# A three-fingered hand holding a sphere of radius 4 cm with spherical fingertips (radius 1 cm).
#
# The fingers are identical 3-joint chains (abduction, then two flexion joints) whose bases sit
# 8 cm from the palm's z axis, 120 degrees apart, each base x axis pointing at that axis.  The
# contacts are soft fingers (kinematically pure rolling) given by their contact coordinates eta;
# no theta is given, so each finger's joint angles are found by inverse kinematics, and closure
# (eq. 5) is then checked.  The eta below were made consistent with a 3-joint finger: each
# fingertip centre was placed on the object's normal at object latitude u_o (-0.25, -0.2, -0.3 rad)
# and longitude -v_o, the fingers' theta found by position IK, and eta located from the poses.
name: three-finger hand, sphere
description: three identical RRR fingers, soft-finger contacts, theta from eta by IK
units: m
object:
  surface: {type: sphere, radius: 0.04}
  pose: {position: [0, 0, 0.075]}               # rotation omitted: identity
fingers:
  - name: f1
    type: chain
    base: {position: [0.08, 0, 0], rotation: {rpy: [0, 0, 3.141592654]}}
    joints:                                     # in the base frame at theta = 0 (finger upright)
      - {name: abduction, type: revolute, axis: [1, 0, 0], point: [0, 0, 0], limits: [-0.6, 0.6]}
      - {name: proximal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0], limits: [-0.5, 1.6]}
      - {name: distal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0.05], limits: [0.0, 1.8]}
    tip: {position: [0, 0, 0.09]}
    # The fingertip sphere is centred on the tip frame; turning its frame by 90 degrees about x
    # puts the chart's poles on the joint axes, away from the pad that touches the object.
    surface: {type: sphere, radius: 0.01,
              pose: {rotation: {axis_angle: {axis: [1, 0, 0], angle: 1.570796327}}}}
  - name: f2
    type: chain
    base: {position: [-0.04, 0.0692820323, 0], rotation: {rpy: [0, 0, 5.235987756]}}
    joints:
      - {name: abduction, type: revolute, axis: [1, 0, 0], point: [0, 0, 0], limits: [-0.6, 0.6]}
      - {name: proximal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0], limits: [-0.5, 1.6]}
      - {name: distal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0.05], limits: [0.0, 1.8]}
    tip: {position: [0, 0, 0.09]}
    surface: {type: sphere, radius: 0.01,
              pose: {rotation: {axis_angle: {axis: [1, 0, 0], angle: 1.570796327}}}}
  - name: f3
    type: chain
    base: {position: [-0.04, -0.0692820323, 0], rotation: {rpy: [0, 0, 1.047197551]}}
    joints:
      - {name: abduction, type: revolute, axis: [1, 0, 0], point: [0, 0, 0], limits: [-0.6, 0.6]}
      - {name: proximal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0], limits: [-0.5, 1.6]}
      - {name: distal, type: revolute, axis: [0, 1, 0], point: [0, 0, 0.05], limits: [0.0, 1.8]}
    tip: {position: [0, 0, 0.09]}
    surface: {type: sphere, radius: 0.01,
              pose: {rotation: {axis_angle: {axis: [1, 0, 0], angle: 1.570796327}}}}
contacts:                     # eta = (alpha_o, alpha_f, psi); full precision keeps closure
  - {finger: f1, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     eta: {alpha_o: [-0.25, -0.15], alpha_f: [-0.17310717604548514, -1.464970934084846],
           psi: 1.6465320310962235}}
  - {finger: f2, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     eta: {alpha_o: [-0.2, -1.994395102], alpha_f: [0.11270178015188667, -1.364295077429534],
           psi: 1.5167240747039044}}
  - {finger: f3, model: soft_finger, friction: {mu: 0.8, torsional: 0.004},
     eta: {alpha_o: [-0.3, 2.044395102], alpha_f: [-0.05945002426110661, -1.5992381725596774],
           psi: 1.593921860424763}}
