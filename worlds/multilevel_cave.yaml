name: multilevel_cave
meshes:
  - {file: multilevel_cave.ply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
start: {x: 33.819142028267407, y: 6.4053059092895177, z: 3.6513999018311245, yaw: -0.013126305427963099}
bounds: {min: [0, 0, 0], max: [80, 60, 36]}
