# The spindle's strategy head=direct-head,body=direct-body (seed 001's Table 1) as a person's sketch
# (format: hds_pbd.demonstration.waypoints). Poses of the spindle frame in the task
# frame, from the start pose to seated; m, rad, s, m/s, N.
version: 1
task: spindle
strategy: head=direct-head,body=direct-body
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.053225457985213664, -0.048175547325635705, -0.25], duration: 1.2, wiggle: true}
  - move: {to: [0.03822545798521364, -0.013382867787788591, -0.25], duration: 0.9}
  - push: {velocity: [-0.03875649686842579, 0.009896158370180918, 0.0], fixture: left, force: 1.0, timeout: 1.5, retry: true}
  - push: {velocity: [-0.019378248434212896, 0.004948079185090459, 0.0], compression: 0.018, timeout: 2.0}
  - move: {to: [-0.037500000000000006, 0.027000000000000003, 0.0], duration: 1.2, pivot: [-0.135, 0.027000000000000003]}
  - move: {to: [-0.0025000000000000022, 0.027000000000000003, 0.0], duration: 1.0}
  - hold: {duration: 0.8}
