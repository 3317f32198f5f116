name: paper_cave
meshes:
  - {file: paper_cave.ply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
start: {x: 7.0264466635175946, y: 31.973435394776409, z: 15.892913852501021, yaw: -1.391609707482764}
bounds: {min: [0, 0, 0], max: [150, 100, 30]}
