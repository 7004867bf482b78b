description: a four-way junction of 1.2 m corridors between four rooms; one robot per room crosses to
  the opposite room
robot_radius: 0.35
robots:
- id: r0
  start: [2.0, 12.2, -0.1326]
  goal: [20.0, 9.8, -0.1326]
- id: r1
  start: [20.0, 12.2, -3.009]
  goal: [2.0, 9.8, -3.009]
- id: r2
  start: [9.8, 2.0, 1.4382]
  goal: [12.2, 20.0, 1.4382]
- id: r3
  start: [9.8, 20.0, -1.4382]
  goal: [12.2, 2.0, -1.4382]
