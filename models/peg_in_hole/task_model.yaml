# Task model of a peg-in-hole task (format: docs/task_model.md).
#
# A rigid rectangular peg, 60 × 20 mm, into a 21 mm wide, 40 mm deep hole with 2 × 2 mm
# chamfers at its mouth: 0.5 mm clearance each side. The hole is cut into one block on a
# load cell. Dimensions chosen for this example (not from a paper). Lengths m, angles rad.

version: 1
name: peg_in_hole
description: >-
  Rigid rectangular peg inserted into a chamfered hole with 0.5 mm clearance each side.

part:
  name: peg
  # Part frame at the peg's centre, x along its length: the tip (bc) at +x. Inserted at
  # θ = π/2, so that the tip points into the hole (+y).
  vertices:
    - {name: a, xy: [-0.030, -0.010]}
    - {name: b, xy: [0.030, -0.010]}
    - {name: c, xy: [0.030, 0.010]}
    - {name: d, xy: [-0.030, 0.010]}
  edges:
    - {name: ab, description: side}
    - {name: bc, description: tip}
    - {name: cd, description: side}
    - {name: da, description: back end}
  shape: {kind: extrusion, height: 0.020}
  mass: 0.05
  material:
    friction: 0.3
    hydroelastic: compliant
    hydroelastic_modulus: 5.0e6
    resolution_hint: 0.002
    relaxation_time: 0.01
    hunt_crossley_dissipation: 5.0
    hydroelastic_margin: 0.0005   # keeps a flat face sliding on the block from chattering

fixtures:
  - name: block
    load_cell: true
    # From the table up to 20 mm above the peg's top face (the task plane at 0.10, the peg
    # 20 mm thick): the peg's whole thickness meets the hole's walls.
    height: 0.130
    mass: 2.0
    material:
      friction: 0.3
      hydroelastic: rigid
      relaxation_time: 0.01
      hydroelastic_margin: 0.0005
    # Counter-clockwise from the front-left outer corner; the hole's walls at x = ±0.0105
    # (the peg's ±0.010 plus 0.5 mm), its bottom at y = 0.040, the chamfers from
    # x = ±0.0125 on the front face to 2 mm inside the hole.
    vertices:
      - [-0.060, 0.000]
      - {name: mouth_left, xy: [-0.0125, 0.000], description: chamfer's outer corner}
      - {name: lip_left, xy: [-0.0105, 0.002], description: chamfer's inner corner}
      - [-0.0105, 0.040]
      - [0.0105, 0.040]
      - {name: lip_right, xy: [0.0105, 0.002], description: chamfer's inner corner}
      - {name: mouth_right, xy: [0.0125, 0.000], description: chamfer's outer corner}
      - [0.060, 0.000]
      - [0.060, 0.060]
      - [-0.060, 0.060]
    edges:
      - {name: front_left, description: front face}
      - {name: chamfer_left}
      - {name: wall_left, description: hole's left wall}
      - {name: bottom, description: hole's bottom}
      - {name: wall_right, description: hole's right wall}
      - {name: chamfer_right}
      - {name: front_right, description: front face}
      - null
      - null
      - null
    pieces:
      left: [[-0.060, 0.000], [-0.0125, 0.000], [-0.0105, 0.002], [-0.0105, 0.040],
             [-0.060, 0.040]]
      right: [[0.0125, 0.000], [0.060, 0.000], [0.060, 0.040], [0.0105, 0.040],
              [0.0105, 0.002]]
      base: [[-0.060, 0.040], [0.060, 0.040], [0.060, 0.060], [-0.060, 0.060]]

workspace:
  origin: [0.0, 0.0]
  yaw: 0.0
  plane_height: 0.10
  robot: scorbot_er7
  robot_base: {xy: [0.0, -0.50], yaw: 1.5707963267948966}

grasp:
  # Held 22 mm behind the centre: the fingers (20 mm wide along the peg, 8 mm thick, from
  # 20 mm below the task plane to above the block) clear the block's front face by 2 mm
  # with the tip on the hole's bottom (at 15 mm they would stand 5 mm inside the block).
  point: [-0.022, 0.0]
  yaw: 0.0
  finger_gap: 0.020

start:
  pose: [0.003, -0.045, 1.5707963267948966, 0.0]   # tip 15 mm in front, 3 mm off centre
# The monitor: a rigid peg in a hole with 0.5 mm of play, pushed on the bottom while the
# sensed pose is off the block by its unknown placement (millimetres), could as well be
# wedged across the walls by the sensed pose alone; a wedge needs side forces of about the
# push over µ, so it pays for explaining a push by squeezing (GeometricMonitorConfig.squeeze).
monitor:
  squeeze: 0.1

goal:
  pose: [0.0, 0.010, 1.5707963267948966, 0.0]      # tip on the hole's bottom
  # The hole's play: with the tip on the bottom the peg's centre stays within the 0.5 mm
  # clearance of the centre line, and it turns at most 0.0265 rad (one tip corner on the
  # bottom, the other on a wall, a side on the opposite chamfer's inner corner). So every
  # pose resting on the bottom is within it.
  tolerance: {position: 0.0005, angle: 0.03}

# Where the peg may be in a contact formation: its centre in front of the block or in the
# hole (not round the block's sides or back), tip first: at most 90° from pointing into the
# hole (θ = π/2).
region:
  x: [-0.060, 0.060]
  y: [null, 0.040]
  yaw: [0.0, 3.141592653589793]

sensors:
  pose_std: [0.0005, 0.0005, 0.002, 0.0]
  force_std: 0.05
  period: 0.001
