"""Drake LeafSystems of the HDS loop, importable from one place.

- :class:`EventPathPlanner`: σ(k), the least-cost event path from the current contact state.
- :class:`ContactStateReplay`: replays a recorded contact-state sequence (a stand-in monitor).
- :class:`ContactEventLogger`: the contact-state event log, one row per event.
- :class:`ProcessMonitor`: γ(k), the contact formation, from the sensed pose and forces.
- :class:`GroundTruthFormation`: the formation in force, from privileged simulator data.
- :class:`SupportLocaliser`: where the supports are, from the recognised contacts; the
  sensed pose relative to them.
- :class:`DiscreteEventController`: u(t), the command of the next planned event.
- :class:`HybridForceVelocityController`: joint torques for a velocity/force command.

Each name loads its module on first use. The update periods are in
:mod:`hds_pbd.systems.periods`.
"""

from importlib import import_module
from typing import Any

# Where each name lives. They load on first use (PEP 562): ``import hds_pbd.systems`` costs
# no more than its own few lines, and ``from hds_pbd.systems import EventPathPlanner`` loads
# the planner's module alone (not the monitors, the controllers or pandas).
_HOME = {
    "HOLD": "discrete_event_controller",
    "RELEASE": "discrete_event_controller",
    "DiscreteEventController": "discrete_event_controller",
    "ContactEventLogger": "event_log",
    "EventLogState": "event_log",
    "EventRow": "event_log",
    "TaskEventRow": "event_log",
    "event_log_columns": "event_log",
    "event_log_frame": "event_log",
    "read_event_log": "event_log",
    "spindle_labels": "event_log",
    "write_event_log": "event_log",
    "NO_PLAN": "event_path_planner",
    "EventPathPlanner": "event_path_planner",
    "PlannerState": "event_path_planner",
    "HybridForceVelocityController": "hybrid_controller",
    "TaskCommandSchedule": "hybrid_controller",
    "CONTROLLER_PERIOD_S": "periods",
    "HDS_PERIOD_S": "periods",
    "GroundTruthFormation": "process_monitor",
    "ProcessMonitor": "process_monitor",
    "ProcessMonitorState": "process_monitor",
    "ContactStateReplay": "replay",
    "SupportLocaliser": "support_localiser",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        value = getattr(import_module(f"hds_pbd.systems.{_HOME[name]}"), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    raise AttributeError(f"module 'hds_pbd.systems' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOME})


__all__ = sorted(_HOME)
