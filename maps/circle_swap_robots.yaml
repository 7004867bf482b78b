description: 8 robots on a 4 m circle in an empty room, each bound for its antipode (symmetric swap)
robot_radius: 0.35
robots:
- id: r0
  start: [10.0, 6.0, 3.1416]
  goal: [2.0, 6.0, 3.1416]
- id: r1
  start: [8.828, 8.828, -2.3562]
  goal: [3.172, 3.172, -2.3562]
- id: r2
  start: [6.0, 10.0, -1.5708]
  goal: [6.0, 2.0, -1.5708]
- id: r3
  start: [3.172, 8.828, -0.7854]
  goal: [8.828, 3.172, -0.7854]
- id: r4
  start: [2.0, 6.0, 0.0]
  goal: [10.0, 6.0, 0.0]
- id: r5
  start: [3.172, 3.172, 0.7854]
  goal: [8.828, 8.828, 0.7854]
- id: r6
  start: [6.0, 2.0, 1.5708]
  goal: [6.0, 10.0, 1.5708]
- id: r7
  start: [8.828, 3.172, 2.3562]
  goal: [3.172, 8.828, 2.3562]
