# A box pushed into a corner: a third task, written from docs/task_model.md alone (the
# finger relief in the back wall added after its first closed-loop run).
version: 1
name: box_corner
description: A 40 x 30 mm box slid into the corner between a back wall and a side wall.
part:
  name: box
  vertices:
    - [-0.020, -0.015]
    - [0.020, -0.015]
    - [0.020, 0.015]
    - [-0.020, 0.015]
  shape: {kind: extrusion, height: 0.020}
  mass: 0.08
  material: {friction: 0.3, hydroelastic: compliant, hydroelastic_modulus: 5.0e6,
             resolution_hint: 0.003, relaxation_time: 0.01, hunt_crossley_dissipation: 5.0}
fixtures:
  # The back wall has a relief for the gripper's far finger (8 mm thick, 20 mm wide, on the
  # box's +y face at the goal: without it the finger met the wall 8 mm before the box did).
  - name: back
    height: 0.130
    mass: 2.0
    material: {friction: 0.3, hydroelastic: rigid, relaxation_time: 0.01}
    vertices:
      - [-0.080, 0.050]
      - {name: relief_left, xy: [0.004, 0.050]}
      - [0.004, 0.061]
      - [0.036, 0.061]
      - {name: relief_right, xy: [0.036, 0.050]}
      - [0.060, 0.050]
      - [0.060, 0.070]
      - [-0.080, 0.070]
    pieces:
      left: [[-0.080, 0.050], [0.004, 0.050], [0.004, 0.070], [-0.080, 0.070]]
      top: [[0.004, 0.061], [0.036, 0.061], [0.036, 0.070], [0.004, 0.070]]
      right: [[0.036, 0.050], [0.060, 0.050], [0.060, 0.070], [0.036, 0.070]]
  - name: side
    height: 0.130
    mass: 2.0
    material: {friction: 0.3, hydroelastic: rigid, relaxation_time: 0.01}
    vertices: [[0.040, -0.040], [0.060, -0.040], [0.060, 0.0495], [0.040, 0.0495]]
workspace:
  plane_height: 0.10
  robot_base: {xy: [0.0, -0.50], yaw: 1.5707963267948966}
grasp:
  point: [0.0, 0.0]
  finger_gap: 0.030
region:
  x: [-0.060, 0.040]
  y: [-0.060, 0.050]
  yaw: [-1.5707963267948966, 1.5707963267948966]
start:
  pose: [-0.030, -0.030, 0.0, 0.0]
goal:
  pose: [0.020, 0.035, 0.0, 0.0]
  tolerance: {position: 0.001, angle: 0.02}
sensors:
  pose_std: [0.0005, 0.0005, 0.002, 0.0]
  force_std: 0.05
