# The LTU cave: the REF paper's open-source simulation cave (LTU-RAI/gazebo_cave_world, world
# file cave_world1; MIT, see ltu_cave/LICENSE and ltu_cave/README.md for the upstream commit).
# Made by
#   cavebench import-sdf cave_world1 --model-path models --out worlds/ltu_cave.yaml \
#     --skip-missing --ground-plane --start -3.0 -20.19 2.0 1.5708
# which composes the poses Gazebo applies on load (the world's <state> block), meshes the
# ground plane (the start tile has no floor of its own: it stands on it) and skips the light and
# the tile cave_tile_2_1 (its model is not in the upstream repository). Then, by hand, so that
# the cave is a closed shell (cavebench world-info: no reachable voxel touches the bounds):
# - every cave_tile_blocker is scaled 1.4: at scale 1 the world's blockers (balls in the tube
#   ends) leave gaps at the floor corners of the ends, through which the free space leaks;
# - a cave_tile_blocker closes the tube end of cave_tile_6_3 that opened into the missing tile
#   (at y = 46.8 m, z = 22.3 m), placed as the world's own blockers sit in a tube end (0.7 m
#   inside the end, 0.6 m above the tube's floor): the second last entry of `meshes`;
# - the entrance is closed by a cap: a cave_tile_blocker in the start tile's gate (its tube end
#   at x = 4.0 m, towards tunnel_entrance), placed the same way: the last entry. The
#   tunnel_entrance model stands outside the cave.
# The start is inside the start tile, 2 m above its floor, facing along +y into the cave.
name: ltu_cave
meshes:
  - {file: ltu_cave/cave_tile_start/cave_tile_start.obj, scale: 1, up_axis: z, pose: {x: -6.0257199999999997, y: -20.189299999999999, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_5/cave_tile_5.obj, scale: 1, up_axis: z, pose: {x: -6.0338799999999999, y: -0.257824, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_9/cave_tile_9.obj, scale: 1, up_axis: z, pose: {x: -6.0260199999999999, y: 19.155100000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_7/cave_tile_7.obj, scale: 1, up_axis: z, pose: {x: -25.9024, y: 19.150700000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_6/cave_tile_6.obj, scale: 1, up_axis: z, pose: {x: -25.909199999999998, y: -0.27655099999999999, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_4/cave_tile_4.obj, scale: 1, up_axis: z, pose: {x: -6.0364800000000001, y: 38.902000000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: 3.5021499999999999, y: -0.34438600000000003, z: 0.358713, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -25.9465, y: -10.5206, z: -0.153031, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_5/cave_tile_5.obj, scale: 1, up_axis: z, pose: {x: -25.8995, y: 38.879199999999997, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_1/cave_tile_1.obj, scale: 1, up_axis: z, pose: {x: -45.561199999999999, y: 19.1462, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_7/cave_tile_7.obj, scale: 1, up_axis: z, pose: {x: -25.899699999999999, y: 58.861400000000003, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_4/cave_tile_4.obj, scale: 1, up_axis: z, pose: {x: -6.0453099999999997, y: 58.853499999999997, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: 3.2598799999999999, y: 38.880200000000002, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: 3.7226699999999999, y: 58.711399999999998, z: 0.50109899999999996, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -6.0590900000000003, y: 68.122, z: 0.21277099999999999, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -25.801600000000001, y: 67.986400000000003, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -35.296300000000002, y: 58.807899999999997, z: 0.46032800000000001, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_6/cave_tile_6.obj, scale: 1, up_axis: z, pose: {x: -65.718100000000007, y: 0.29951899999999998, z: 9.9546700000000001, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -45.498800000000003, y: 10.3688, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -55.461300000000001, y: 18.885400000000001, z: 0.43507800000000002, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -65.569199999999995, y: -8.7094900000000006, z: 10.5898, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -65.608099999999993, y: 9.1970899999999993, z: 10.376300000000001, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -74.534199999999998, y: 0.20797299999999999, z: 10.3101, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: 3.0374699999999999, y: 19.069700000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_ramp2/cave_tile_ramp2.obj, scale: 1, up_axis: z, pose: {x: -45.834200000000003, y: 0.011894, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 1.5420799999999999}}
  - {file: ltu_cave/cave_tile_6_3/cave_tile_6_3.obj, scale: 1, up_axis: z, pose: {x: -40.964500000000001, y: 38.851500000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -62.570999999999998, y: 37.571899999999999, z: 18.653600000000001, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -72.535200000000003, y: 46.968899999999998, z: 18.477399999999999, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -22.840199999999999, y: 56.659500000000001, z: 22.981100000000001, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -23.333600000000001, y: 36.675699999999999, z: 23.087, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -45.493899999999996, y: 47.984200000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -55.356200000000001, y: 38.832000000000001, z: 0, roll: 1.5707999999999998, pitch: -0, yaw: 0}}
  - {file: ltu_cave/tunnel_entrance/Entrance.obj, scale: 0.01, up_axis: z, pose: {x: 3.3310200000000001, y: -20.573, z: 0, roll: 0, pitch: -0, yaw: 1.5720799999999999}}
  - {file: ltu_cave/primitives/ground_plane_link_plane.ply, scale: 1, up_axis: z, pose: {x: 0, y: 0, z: 0, roll: 0, pitch: -0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: -32.70, y: 46.10, z: 22.90, roll: 1.5707999999999998, pitch: 0, yaw: 0}}
  - {file: ltu_cave/cave_tile_blocker/cave_tile_blocker.obj, scale: 1.4, up_axis: z, pose: {x: 3.27, y: -20.19, z: 0.30, roll: 1.5707999999999998, pitch: 0, yaw: 0}}
start: {x: -3, y: -20.190000000000001, z: 2, yaw: 1.5708}
bounds: {min: [-77.241203308105469, -30.189300537109375, -3.2863142490386963], max: [6.4296703338623047, 70.968292236328125, 30.195140838623047]}
