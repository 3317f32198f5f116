name: paper_cave_large
meshes:
  - {file: paper_cave_large.ply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
start: {x: 13.847846479959532, y: 6.2144062451988828, z: 15.077547225637012, yaw: -0.24700987272337788}
bounds: {min: [0, 0, 0], max: [230, 170, 30]}
