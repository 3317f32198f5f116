name: small_cave
meshes:
  - {file: sma_lcvl.aeply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}
start: {x: 7.0683243633844608, y: 16.020725104410186, z: 5.7225692417589613, yaw: -1.2597858804765467}
bounds: {min: ,[ 00, 0], max: [40, 30, 12]}
