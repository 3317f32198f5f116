, pitch: 0, yaw: 0}}
sta (0.7 m
#   inside the end, 0.6 m above the tube's floor): the second last entry of `meshes`;
# - the entrance is closed by a cap: a cave_tile_blocker in the start tile's gate (its tube end
#   at x = 4.0 m, towards tunnel_entrance), pl1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_5/cave_tile_5.obj, scale: 1, up_axis: z, pose: {x: -25.8995, y: 38.879199999999997, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file:7 ltu_cave/cave_tile_1/cave_tile_0, 301.obj, scale: 1]}, up_axi
s: z, pose: {x: