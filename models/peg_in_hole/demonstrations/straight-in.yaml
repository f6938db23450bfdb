# The peg straight in: aligned with the hole in front of it, pushed in until the bottom is
# felt, held there (format: hds_pbd.demonstration.waypoints). Poses of the peg frame in the
# task frame (x m, y m, θ rad); the peg's tip points into the hole at θ = π/2.
version: 1
task: peg_in_hole
strategy: straight-in
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.0, -0.04, 1.5707963267948966], duration: 1.0, wiggle: true}
  - push: {velocity: [0.0, 0.02, 0.0], fixture: block, force: 1.0, timeout: 3.5, retry: true}
  - move: {to: [0.0, 0.0104, 1.5707963267948966], duration: 0.5}
  - hold: {duration: 0.8}
