# The spindle's strategy head=guided,body=push-forward (seed 001's Table 1) as a person's sketch
# (format: hds_pbd.demonstration.waypoints). Poses of the spindle frame in the task
# frame, from the start pose to seated; m, rad, s, m/s, N.
version: 1
task: spindle
strategy: head=guided,body=push-forward
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.06044750800563886, -0.014972226666462737, -0.173], duration: 1.4, wiggle: true}
  - push: {velocity: [0.0034427667522519086, 0.019701455709911105, 0.0], fixture: right, force: 0.5, timeout: 2.0, retry: true}
  - move: {by: [0.00025820750641889314, 0.0014776091782433328, 0.0], duration: 0.3}
  - push: {velocity: [-0.029552183564866656, 0.005164150128377862, 0.0], fixture: left, force: 1.0, timeout: 3.0}
  - push: {velocity: [-0.02, 0.0, 0.0], compression: 0.018, timeout: 2.0}
  - move: {to: [-0.03773877747530524, 0.03301942761540945, 0.07], duration: 1.3, pivot: [-0.135, 0.026200000000000005]}
  - push: {velocity: [0.014963265003799193, 0.0010491427100629916, 0.0], fixture: right, force: 0.5, timeout: 2.0}
  - move: {to: [-0.01949999999999999, 0.026200000000000005, 0.0], duration: 1.0, pivot: [-0.135, 0.026200000000000005]}
  - move: {to: [-0.0025000000000000022, 0.027000000000000003, 0.0], duration: 0.8}
  - hold: {duration: 0.8}
