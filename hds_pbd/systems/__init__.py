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
"""

from hds_pbd.systems.discrete_event_controller import HOLD, RELEASE, DiscreteEventController
from hds_pbd.systems.event_log import (
    ContactEventLogger,
    EventLogState,
    EventRow,
    event_log_frame,
    read_event_log,
    write_event_log,
)
from hds_pbd.systems.event_path_planner import NO_PLAN, EventPathPlanner, PlannerState
from hds_pbd.systems.hybrid_controller import HybridForceVelocityController, TaskCommandSchedule
from hds_pbd.systems.process_monitor import (
    GroundTruthFormation,
    ProcessMonitor,
    ProcessMonitorState,
)
from hds_pbd.systems.replay import ContactStateReplay
from hds_pbd.systems.support_localiser import SupportLocaliser

__all__ = [
    "HOLD",
    "RELEASE",
    "NO_PLAN",
    "DiscreteEventController",
    "HybridForceVelocityController",
    "TaskCommandSchedule",
    "ContactEventLogger",
    "ContactStateReplay",
    "EventLogState",
    "EventPathPlanner",
    "EventRow",
    "GroundTruthFormation",
    "PlannerState",
    "ProcessMonitor",
    "ProcessMonitorState",
    "SupportLocaliser",
    "event_log_frame",
    "read_event_log",
    "write_event_log",
]
