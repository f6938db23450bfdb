# The peg's tip put on the block's front face right of the hole, then slid along the face,
# pressing 0.5 mm, until it drops over the chamfer into the hole, and pushed to the bottom
# (format: hds_pbd.demonstration.waypoints).
version: 1
task: peg_in_hole
strategy: slide-along-face
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.028, -0.036, 1.5707963267948966], duration: 1.0, wiggle: true}
  - push: {velocity: [0.0, 0.01, 0.0], fixture: block, force: 0.5, timeout: 2.0, retry: true}
  - move: {by: [0.0, 0.0005, 0.0], duration: 0.3}
  - move: {to: [0.0, -0.0295, 1.5707963267948966], duration: 1.6}
  - push: {velocity: [0.0, 0.02, 0.0], fixture: block, force: 1.0, timeout: 3.0}
  - move: {to: [0.0, 0.0104, 1.5707963267948966], duration: 0.5}
  - hold: {duration: 0.8}
