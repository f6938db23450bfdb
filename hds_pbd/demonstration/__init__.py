"""Demonstrations on the free part: by a simulated person or by teleoperation.

:mod:`hds_pbd.demonstrator` and :mod:`hds_pbd.teleop` run the sessions; the parts are here.

Modules
-------
free_spindle
    ``AddFreePart``: the ``free_spindle`` plant of a task (``AddFreeSpindle``: the
    spindle's), its sensors and the true load-cell forces, driven by a hand (a plan, or an
    input device).
task_setting
    ``load_task_setting``: a built task directory as a free-part session needs it (its
    part, start pose, sensor noise, load cells, catalogue), for both kinds of session.
writer
    ``session_recording``: a session's samples as a recording, the truth labelled from the
    true pose (one writer for both kinds of session); ``relabel``.
plans
    The strategies of seed 001's Table 1 as plans of segments, and the person's style.
hand
    The simulated person's hand, a LeafSystem that plays a plan.
signatures
    Which strategy a recording used, from its contact states.
devices
    Teleoperation's commands, limits and input devices (script, keyboard, gamepad).
command_source
    ``TeleopCommandSource``, the LeafSystem that turns an input device into a set-point.
"""
