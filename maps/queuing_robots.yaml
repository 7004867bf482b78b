description: a 1 m x 4 m passage passed in single file; r1 is nearest it but has the shortest path
robot_radius: 0.35
robots:
- id: r0
  start: [3.0, 5.0, 0.0]
  goal: [18.5, 5.0, 0.0]
- id: r1
  start: [7.0, 6.6, -0.0154]
  goal: [13.5, 6.5, -0.0154]
- id: r2
  start: [5.5, 3.0, -0.0476]
  goal: [16.0, 2.5, -0.0476]
- id: r3
  start: [4.0, 8.0, -0.037]
  goal: [17.5, 7.5, -0.037]
