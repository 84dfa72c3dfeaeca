object:
  surface: {type: sphere, radius: 0.02}
  pose: {position: [0, 0, 0.14]}
contacts:
  - {finger: index, model: soft_finger}
fingers:
  - {name: index, type: urdf, urdf: models/finger.urdf, base_link: base, tip_link: tpi,
     theta: [0, 0, 0, 0]}
