# classic grasp analysis: an articulated finger, contacts given by point and normal
object:
  pose: {position: [0.0, 0.0, 0.08], rotation: {rpy: [0.1, 0, 0]}}   # no surface needed
fingers:
  - name: index
    type: chain
    base: {position: [0.03, 0, 0], rotation: {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}
    joints:                    # screw axes in the finger base frame at theta = 0
      - {type: revolute, axis: [0, 0, 1], point: [0, 0, 0], limits: [-1.6, 1.6]}
      - {type: revolute, axis: [0, 1, 0], point: [0, 0, 0]}
      - {type: prismatic, axis: [1, 0, 0]}
    tip: {position: [0.06, 0, 0]}   # tip frame at theta = 0, in the base frame
    theta: [0.1, -0.4, 0.01]
contacts:                      # link k: the body moved by joint k; point and normal in the base
  - {finger: index, link: 2, model: point_with_friction,            # frame at theta = 0,
     point: [0.02, 0, 0.005], normal: [0, 0, 1]}                    # normal into the object
  - {finger: index, model: soft_finger, point: [0.06, 0, 0], normal: [1, 0, 0]}  # default: tip
