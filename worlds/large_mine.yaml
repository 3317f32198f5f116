name: large_mine
meshes:
  - {file: large_mine.ply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
start: {x: 13.863273354512767, y: 10, z: 5.1888088043837772, yaw: 0}
bounds: {min: [0, 0, 0], max: [530, 270, 30]}
