# Goal for examples/plan_flat_finger.yaml: the ball elsewhere on the table, turned, and the
# finger touching the ball at a given point, about 31° off the top at the goal pose.
object_pose:
  position: [0.12, 0.05, 0.05]
  rotation: {rpy: [1.0, 0.4, -0.6]}
contacts:
  - null
  - {alpha_o: [0.4229770701122095, -2.6285647225579893]}
