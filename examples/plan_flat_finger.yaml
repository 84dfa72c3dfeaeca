# A ball (radius 5 cm) rolled between a table and a flat fingertip above it: the first of the
# two experiments the planning section of Han & Trinkle reports from its companion paper.
#
# The table is a fixed body with a plane; the finger is a free fingertip carrying a plane
# (normal +z of its frame, towards the ball).  Both contacts roll purely, with friction, so that
# `dexkin plan` watches force closure along the plan.  The finger touches the ball 20° off the
# top; its pose follows from eta (closure).  Plan it with
#
#     dexkin plan examples/plan_flat_finger.yaml --goal examples/goals/plan_flat_finger.yaml \
#         --out plan.npz
name: ball between a table and a flat finger
description: sphere on a fixed plane under a free flat fingertip, pure rolling, friction 0.8
units: m
object:
  surface: {type: sphere, radius: 0.05}
  pose:
    position: [0.02, -0.01, 0.05]
    rotation: {rpy: [0.3, -0.2, 0.1]}
fingers:
  - {name: table, type: fixed, surface: {type: plane}}
  - {name: finger, type: free, surface: {type: plane}}
contacts:
  - {finger: table, model: pure_rolling, friction: {mu: 0.8, torsional: 0.002}}  # eta located
  - {finger: finger, model: pure_rolling, friction: {mu: 0.8, torsional: 0.002},
     eta: {alpha_o: [0.9700064484862725, -0.3984623944050036], alpha_f: [0.01, -0.02], psi: 0.4}}
