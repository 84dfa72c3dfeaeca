# examples/paper_section3.yaml: the paper's Section 3 grasp
object:
  surface: {type: sphere, radius: 1.0}
  pose: {position: [0, 0, 0], rotation: {quaternion_wxyz: [1, 0, 0, 0]}}
fingers:                       # free fingertips: 6-DOF, pose follows from eta and closure
  - {name: left,  type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:                      # eta in the paper's order; friction optional
  - {finger: left,  model: pure_rolling, eta: {alpha_o: [0, 0], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5773503, torsional: 0.05}}
  - {finger: right, model: pure_rolling, object_point: [-0.5, -0.8660254, 0],
     eta: {alpha_o: [0, 2.0943951], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5773503, torsional: 0.05}}
