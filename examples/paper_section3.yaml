# examples/paper_section3.yaml: the paper's Section 3 grasp
# mu = tan 30 deg to double precision (0.5773502691896257, the float nearest it); the second
# contact's longitude v_o = 2 pi / 3 to seven decimals (2.0943951, 2.4e-9 short).  The chord then
# meets each normal at 30 deg = atan(mu) to within 1.2e-9 rad, and `dexkin analyze` reports the
# grasp on the force-closure boundary (|depth| <= 1e-9), as in the paper.  (A float cannot hold
# tan 30 deg exactly; with mu rounded to 0.5773503 the grasp would be inside the cones by 1e-8.)
object:
  surface: {type: sphere, radius: 1.0}
  pose: {position: [0, 0, 0], rotation: {quaternion_wxyz: [1, 0, 0, 0]}}
fingers:                       # free fingertips: 6-DOF, pose follows from eta and closure
  - {name: left,  type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:                      # eta in the paper's order; friction optional
  - {finger: left,  model: pure_rolling, eta: {alpha_o: [0, 0], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5773502691896257, torsional: 0.05}}
  - {finger: right, model: pure_rolling, eta: {alpha_o: [0, 2.0943951], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5773502691896257, torsional: 0.05}}
