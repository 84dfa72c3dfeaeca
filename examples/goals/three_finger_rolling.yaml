# Goal for examples/hand_three_finger_rolling.yaml: the ball lifted 4 mm and turned ~15°, and the
# three fingertips at new points on the ball, all at once (a dextrous goal, section 5).  It was
# drawn by dexkin.planning.shooting.sample_reachable_goal (seed 7): random commands whose path
# keeps the joint limits, the charts and force closure; the planner is not told them.
#     dexkin plan examples/hand_three_finger_rolling.yaml \
#         --goal examples/goals/three_finger_rolling.yaml --out plan.npz
object_pose:
  position: [-0.003429363633, 0.002684390503, 0.09894274641]
  rotation:
    matrix: [[0.967122275504238, 0.158941320289467, 0.198524962984875],
             [-0.161923465758592, 0.986802554591502, -0.001228612392832],
             [-0.196100217899499, -0.030957631633039, 0.980095061503445]]
contacts:
  - {alpha_o: [0.053027786195, -0.052119260941]}
  - {alpha_o: [-0.053869444317, -2.15474803357]}
  - {alpha_o: [-0.082162228457, 2.025669641371]}
tolerance: {position: 1.0e-5, angle: 1.0e-5, contact: 1.0e-5}
