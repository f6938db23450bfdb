# Task model of the spindle insertion task (format: docs/task_model.md).
#
# A compressible spindle is pushed between two supports, each with a rebate (notch) in its
# inner face: head (spring-loaded end cap) into the left rebate, compress, tail into the
# right one. Every number below is the one the code used before this file existed; the
# comment beside it says where it comes from:
#   dimensions.py  hds_pbd/plant/dimensions.py (SpindleDimensions, SupportDimensions,
#                  ScorbotDimensions, TaskLayout, TaskDimensions)
#   geometry.py    hds_pbd/contact/geometry.py (names and order of vertices and edges)
#   model_files.py hds_pbd/plant/model_files.py (what models/spindle.sdf, supports.sdf hold)
#   kinematics.py  hds_pbd/plant/kinematics.py (X_TOOL_SPINDLE: the grasp)
#   plant.yaml     hds_pbd/data/scenarios/plant.yaml (the sensors of every plant scenario)
# Lengths m, angles rad, masses kg, stiffness N/m, moduli Pa, times s.

version: 1
name: spindle
description: >-
  Compressible spindle (paper-towel holder) inserted between two supports with rebates,
  by a Scorbot ER-VII holding it with the gripper pointing down.

# The moving part in its own frame S: on the spindle axis at the midpoint of the
# uncompressed spindle, x from the head (cap) to the tail (dimensions.py, module docstring).
part:
  name: spindle
  # Counter-clockwise seen from above. ±0.1375 = ±free_length/2 (0.275 / 2), ±0.015 =
  # ±radius (dimensions.py SpindleDimensions); names and order from geometry.py.
  vertices:
    - {name: a, xy: [-0.1375, -0.015], description: head-front}
    - {name: b, xy: [0.1375, -0.015], description: tail-front}
    - {name: c, xy: [0.1375, 0.015], description: tail-back}
    - {name: d, xy: [-0.1375, 0.015], description: head-back}
  # Side k runs from vertex k to vertex k + 1 (geometry.py SPINDLE_EDGES).
  edges:
    - {name: ab, description: front side}
    - {name: bc, description: tail face}
    - {name: cd, description: back side}
    - {name: da, description: head face}
  # A tube and a cap, cylinders along x_S of radius 0.015 (model_files.py spindle_sdf),
  # rather than an extruded outline.
  shape: {kind: cylinder}
  mass: 0.15                        # the tube (dimensions.py tube_mass)
  material:
    friction: 0.4                   # dimensions.py SpindleDimensions.friction
    hydroelastic: compliant
    hydroelastic_modulus: 5.0e6     # dimensions.py hydroelastic_modulus
    resolution_hint: 0.004          # dimensions.py resolution_hint
    relaxation_time: 0.01           # dimensions.py relaxation_time
    hunt_crossley_dissipation: 5.0  # dimensions.py hunt_crossley_dissipation
  # The spring-loaded end cap: vertices a and d move by δ along +x_S, δ in [0, stroke].
  compliance:
    vertices: [a, d]
    direction: [1.0, 0.0]
    stroke: 0.045                   # dimensions.py cap_travel
    stiffness: 150.0                # dimensions.py spring_stiffness
    preload: 0.005                  # dimensions.py spring_preload
    damping: 2.0                    # dimensions.py cap_damping, N·s/m
    mass: 0.02                      # dimensions.py cap_mass
    length: 0.060                   # dimensions.py cap_length (the cap along x_S)
    overlap_margin: 0.050           # dimensions.py tube_head_margin (tube end to head face)

# The fixtures in the task plane (world x to the right, y away from the robot, origin
# midway between the supports on the line of their front edges: dimensions.py). Each is a
# body on a load cell. Outline counter-clockwise; the x values are ±gap/2 = ±0.120,
# ±(gap/2 + rebate_depth) = ±0.135, ±(gap/2 + thickness) = ±0.150, the y values 0, lip =
# 0.010, lip + rebate_width = 0.010 + 0.034, depth = 0.080 (dimensions.py SupportDimensions);
# 0.044000000000000004 is that sum as the code computes it in double precision, so that
# the geometry from this file is the code's to the last bit (the recorded event logs of
# tests/test_regression_event_logs.py depend on it). The
# two concave vertices of each rebate take no contact and no name (left.v4, left.v5,
# right.v6, right.v7 are generated). Edges are numbered as geometry.py numbers them.
fixtures:
  - name: left
    load_cell: true
    height: 0.130                   # dimensions.py SupportDimensions.height
    mass: 1.0                       # dimensions.py SupportDimensions.mass
    material: &support_material
      friction: 0.4                 # dimensions.py SupportDimensions.friction
      hydroelastic: rigid           # model_files.py supports_sdf
      relaxation_time: 0.01         # model_files.py: the spindle's relaxation time
      hunt_crossley_dissipation: 0.0
    vertices:
      - {name: F, xy: [-0.150, 0.000], description: front-outer corner}
      - {name: A, xy: [-0.120, 0.000], description: front-inner corner}
      - {name: B, xy: [-0.120, 0.010], description: lip corner}
      - [-0.135, 0.010]
      - [-0.135, 0.044000000000000004]
      - {name: C, xy: [-0.120, 0.044000000000000004], description: rebate mouth corner}
      - {name: D, xy: [-0.120, 0.080], description: back-inner corner}
      - {name: E, xy: [-0.150, 0.080], description: back-outer corner}
    # Side k runs from vertex k to vertex k + 1, and so does its contact parameter.
    edges:
      - {name: "1", description: front edge}
      - {name: "2", description: inner face of the lip}
      - {name: "3", description: front wall of the rebate}
      - {name: "4", description: rebate floor}
      - {name: "5", description: back wall of the rebate}
      - {name: "6", description: inner face behind the rebate}
      - {name: "7", description: back edge}
      - {name: "8", description: outer face}
    # The convex blocks the support is made of (model_files.py: one SDF box each).
    pieces:
      wall: [[-0.150, 0.000], [-0.135, 0.000], [-0.135, 0.080], [-0.150, 0.080]]
      lip: [[-0.135, 0.000], [-0.120, 0.000], [-0.120, 0.010], [-0.135, 0.010]]
      back: [[-0.135, 0.044000000000000004], [-0.120, 0.044000000000000004], [-0.120, 0.080], [-0.135, 0.080]]
  - name: right
    load_cell: true
    height: 0.130
    mass: 1.0
    material: *support_material
    vertices:
      - {name: G, xy: [0.120, 0.000], description: front-inner corner}
      - {name: L, xy: [0.150, 0.000], description: front-outer corner}
      - {name: K, xy: [0.150, 0.080], description: back-outer corner}
      - {name: J, xy: [0.120, 0.080], description: back-inner corner}
      - {name: I, xy: [0.120, 0.044000000000000004], description: rebate mouth corner}
      - [0.135, 0.044000000000000004]
      - [0.135, 0.010]
      - {name: H, xy: [0.120, 0.010], description: lip corner}
    # The mirror image of the left support: its edges run clockwise (geometry.py numbers
    # both supports from the front edge round the rebate to the outer face).
    edge_direction: clockwise
    edges:
      - {name: "9", description: front edge}
      - {name: "16", description: outer face}
      - {name: "15", description: back edge}
      - {name: "14", description: inner face behind the rebate}
      - {name: "13", description: back wall of the rebate}
      - {name: "12", description: rebate floor}
      - {name: "11", description: front wall of the rebate}
      - {name: "10", description: inner face of the lip}
    pieces:
      wall: [[0.135, 0.000], [0.150, 0.000], [0.150, 0.080], [0.135, 0.080]]
      lip: [[0.120, 0.000], [0.135, 0.000], [0.135, 0.010], [0.120, 0.010]]
      back: [[0.120, 0.044000000000000004], [0.135, 0.044000000000000004], [0.135, 0.080], [0.120, 0.080]]

# Where the task sits: the task plane is z = plane_height in world, the task frame is the
# world frame (origin, yaw), the robot's base stands at robot_base (dimensions.py TaskLayout).
workspace:
  origin: [0.0, 0.0]
  yaw: 0.0
  plane_height: 0.10                # TaskLayout.spindle_height
  robot: scorbot_er7                # models/scorbot_er7.sdf
  robot_base: {xy: [0.0, -0.50], yaw: 1.5707963267948966}  # TaskLayout: π/2, facing +y

# How the part is held: the tool point at `point` of the part frame, the tool's y axis
# along the part's x axis turned by `yaw`, the gripper pointing down (kinematics.py
# X_TOOL_SPINDLE); the fingers close on the spindle's diameter (ScorbotDimensions.finger_gap).
grasp:
  point: [0.0, 0.0]
  yaw: 0.0
  finger_gap: 0.030

# Poses (x m, y m, θ rad, δ m) of the part frame in the task frame.
start:
  pose: [0.0, -0.08, 0.0, 0.0]      # TaskLayout.start_pose: in front, no contact
goal:
  # TaskDimensions.goal_pose: both ends on the rebate floors, x = 0.135 - 0.1375, y = the
  # rebate's centre line (lip + rebate_width / 2), δ = 0.275 - (0.240 + 2 × 0.015).
  pose: [-0.0025, 0.027, 0.0, 0.005]
  # Within the rebates' play: (0.034 - 2 × 0.015) / 2 = 2 mm across; the most the spindle
  # can turn in them, corner to corner (a on the front wall, c on the back: 0.0149 rad); the
  # compression that turn adds to the 5 mm (2 × 0.015 × sin 0.0149 = 0.45 mm). So every pose
  # seated in both rebates is within it.
  tolerance: {position: 0.002, angle: 0.015, compression: 0.001}

# Where the spindle may be in a contact formation (the enumeration's task region, as
# formations.py held it): its middle between the supports' inner faces (±gap/2,
# dimensions.py SupportDimensions.gap), not behind their back edge (depth), at most 90°
# from level (head on the left).
region:
  x: [-0.12, 0.12]
  y: [null, 0.08]
  yaw: [-1.5707963267948966, 1.5707963267948966]

# Sensor noise, zero-mean Gaussian (plant.yaml `sensors`): pose (x m, y m, θ rad, δ m),
# each support's force (N), sampled every period (s).
sensors:
  pose_std: [0.0005, 0.0005, 0.002, 0.0002]
  force_std: 0.05
  period: 0.001
