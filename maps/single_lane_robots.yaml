description: a 14 m single-lane corridor with one passing bay; two robots enter from each end
robot_radius: 0.35
robots:
- id: r0
  start: [3.5, 3.5, -0.0666]
  goal: [21.5, 2.3, -0.0666]
- id: r1
  start: [1.8, 5.2, -0.0238]
  goal: [22.8, 4.7, -0.0238]
- id: r2
  start: [20.5, 3.5, -3.075]
  goal: [2.5, 2.3, -3.075]
- id: r3
  start: [22.2, 5.2, -3.1178]
  goal: [1.2, 4.7, -3.1178]
