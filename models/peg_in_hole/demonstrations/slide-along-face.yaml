# The peg's tip put on the block's front face right of the hole, tilted by 0.03 rad so that
# one tip corner leads, then slid along the face, pressing 0.5 mm and turning upright, until
# it drops over the chamfer into the hole, and pushed to the bottom (format:
# hds_pbd.demonstration.waypoints). Slid with the tip flat on the face, the simulated
# contact chatters (the load cell reading ~2 N and 0 on alternate 1 ms steps).
version: 1
task: peg_in_hole
strategy: slide-along-face
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.028, -0.036, 1.6007963267948966], duration: 1.0, wiggle: true}
  - push: {velocity: [0.0, 0.01, 0.0], fixture: block, force: 0.5, timeout: 2.0, retry: true}
  - move: {by: [0.0, 0.0005, 0.0], duration: 0.3}
  - move: {to: [0.0, -0.0295, 1.5707963267948966], duration: 1.6}
  - push: {velocity: [0.0, 0.02, 0.0], fixture: block, force: 1.0, timeout: 3.0}
  - move: {to: [0.0, 0.0104, 1.5707963267948966], duration: 0.5}
  - hold: {duration: 0.8}
