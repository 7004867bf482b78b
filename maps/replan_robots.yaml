description: a narrow corridor with a north branch and a longer open southern route; r3 has the lowest
  priority and gains by the detour
robot_radius: 0.35
robots:
- id: r0
  start: [2.0, 7.0, 0.0]
  goal: [18.0, 7.0, 0.0]
- id: r1
  start: [3.0, 8.8, 0.0129]
  goal: [18.5, 9.0, 0.0129]
- id: r2
  start: [10.0, 10.3, -0.6273]
  goal: [18.0, 4.5, -0.6273]
- id: r3
  start: [5.8, 6.0, 0.1083]
  goal: [15.0, 7.0, 0.1083]
