# The spindle's strategy head=delayed,body=direct-body (seed 001's Table 1) as a person's sketch
# (format: hds_pbd.demonstration.waypoints). Poses of the spindle frame in the task
# frame, from the start pose to seated; m, rad, s, m/s, N.
version: 1
task: spindle
strategy: head=delayed,body=direct-body
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.03732816080430787, -0.03087213577471827, -0.05], duration: 1.2, wiggle: true}
  - move: {to: [0.029328160804307876, -0.01087213577471827, -0.05], duration: 0.7}
  - push: {velocity: [-0.03, 0.0, 0.0], fixture: left, force: 1.0, timeout: 1.5, retry: true}
  - push: {velocity: [-0.02, 0.0, 0.0], compression: 0.036, timeout: 2.5}
  - move: {to: [-0.025712025916832748, 0.016326764045859893, 0.067], duration: 1.4}
  - push: {velocity: [0.011973076074052982, 0.0008033986089980814, 0.0], fixture: right, force: 0.5, timeout: 2.5}
  - move: {to: [-0.0025000000000000022, 0.027000000000000003, 0.0], duration: 1.6}
  - hold: {duration: 0.8}
