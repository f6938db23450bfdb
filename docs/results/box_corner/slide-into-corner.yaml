# The box tilted by 0.03 rad, its lower right corner against the side wall, slid along it up
# to the back wall, then turned square into the corner (written from docs/sketches.md).
version: 1
task: box_corner
strategy: corner-along-side
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.010, -0.020, 0.03], duration: 1.0, wiggle: true}
  - push: {velocity: [0.015, 0.0, 0.0], fixture: side, force: 0.8, timeout: 2.0, retry: true}
  - move: {by: [0.0005, 0.0, 0.0], duration: 0.3}
  - push: {velocity: [0.0, 0.02, 0.0], fixture: back, force: 0.8, timeout: 3.0}
  - move: {to: [0.0203, 0.0353, 0.0], duration: 0.8}
  - hold: {duration: 0.8}
