# The peg tilted by 0.15 rad, its left tip corner (c) brought down onto the hole's left
# chamfer, then turned upright about it into the hole and pushed to the bottom (format:
# hds_pbd.demonstration.waypoints). The upright pose after the turn has the tip 6 mm inside
# the hole, past the chamfer; on the way the corner presses up to 0.6 mm into the chamfer.
version: 1
task: peg_in_hole
strategy: tilt-and-rotate
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.00287, -0.03117, 1.7207963267948966], duration: 1.2, wiggle: true}
  - push: {velocity: [0.0, 0.01, 0.0], fixture: block, force: 0.5, timeout: 2.0, retry: true}
  - move: {to: [0.0, -0.024, 1.5707963267948966], duration: 1.2}
  - push: {velocity: [0.0, 0.02, 0.0], fixture: block, force: 1.0, timeout: 2.5}
  - move: {to: [0.0, 0.0104, 1.5707963267948966], duration: 0.5}
  - hold: {duration: 0.8}
