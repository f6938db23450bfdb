# Execution scenarios (hds_pbd.execution.Scenario); load with
# hds_pbd.execution.load_scenario(name). Each is one tree: the plant scenario (a name in
# plant.yaml beside this file) and the sections periods, process_monitor, planner,
# controller and run; a key left out keeps Scenario's default. Periods in s, forces in N.
# The blocks' periods (periods: monitor_period_s, planner_period_s, dec_period_s,
# controller_period_s) default to hds_pbd.systems.periods.HDS_PERIOD_S; set them here only
# to run a block at another rate. A scenario may also give its own perturbations (a
# distribution written as in ../perturbations.yaml, e.g.
#   perturbations:
#     spring_scale: !Uniform {min: 0.6, max: 1.4}
# ), which a run given a perturbation file (--perturb) draws from instead; none here does.

default:
  plant: scorbot_weld
  process_monitor:
    monitor: learned
    localise: true
  planner:
    exploration: false
    cost_model: path-length
    failure_factor: 4.0
    confirm_s: 0.2
    restart_s: 8.0
    max_restarts: 2
  controller:
    speed_scale: 0.5
    stall_s: 2.0
    undemonstrated: witness
    reach_m: 0.01
    compression_gain: 600.0
  run:
    goal_hold_s: 1.0
    stuck_s: 12.0
    max_force_n: 40.0

# A short run for tests and smoke checks.
quick:
  plant: scorbot_weld
  run:
    time_limit_s: 20.0
    goal_hold_s: 0.5
    stuck_s: 8.0

# The loop as seed 001 describes it: the planner replans from every recognised event, and
# nothing else recovers a run (no restarts, no support localiser, no harder push where the
# cap is compressed less than demonstrated). The default's restarts, localiser and
# compression push are this project's additions; this scenario measures what they change.
paper:
  planner:
    restart_s: .inf
  process_monitor:
    localise: false
  controller:
    compression_gain: 0.0

# The default loop on the imperfect robot: backlash, joint compliance and a compliant grasp
# (plant scenario scorbot_imperfect; values and sources in docs/imperfect_robot.md).
imperfect:
  plant: scorbot_imperfect
