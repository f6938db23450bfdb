# The spindle's strategy head=guided,body=creep-over (seed 001's Table 1) as a person's sketch
# (format: hds_pbd.demonstration.waypoints). Poses of the spindle frame in the task
# frame, from the start pose to seated; m, rad, s, m/s, N.
version: 1
task: spindle
strategy: head=guided,body=creep-over
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.06044750800563886, -0.014972226666462737, -0.173], duration: 1.4, wiggle: true}
  - push: {velocity: [0.0034427667522519086, 0.019701455709911105, 0.0], fixture: right, force: 0.5, timeout: 2.0, retry: true}
  - move: {by: [0.00025820750641889314, 0.0014776091782433328, 0.0], duration: 0.3}
  - push: {velocity: [-0.029552183564866656, 0.005164150128377862, 0.0], fixture: left, force: 1.0, timeout: 3.0}
  - push: {velocity: [-0.02, 0.0, 0.0], compression: 0.018, timeout: 2.0}
  - move: {to: [-0.025636846486751186, 0.021527280964860725, -0.05], duration: 1.0, pivot: [-0.135, 0.027000000000000003]}
  - push: {velocity: [0.011985003124739596, -0.00059975003124814, 0.0], fixture: right, force: 0.5, timeout: 2.0}
  - move: {to: [-0.009500000000000008, 0.027000000000000003, 0.0], duration: 1.4, pivot: [-0.135, 0.027000000000000003]}
  - move: {to: [-0.0025000000000000022, 0.027000000000000003, 0.0], duration: 0.8}
  - hold: {duration: 0.8}
