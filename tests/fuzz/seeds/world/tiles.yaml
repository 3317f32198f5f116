name: tiles
meshes:
  - {file: tile.obj, scale: 2.0, up_axis: y, pose: {x: 1, y: 2, z: 0, roll: 0, pitch: 0, yaw: 1.57}}
  - {file: small_cave.ply, pose: {x: 20, y: 0, z: 0}}
start: {x: 2, y: 2, z: 1, yaw: 0}
bounds: {min: [0, 0, 0], max: [40, 20, 20]}
