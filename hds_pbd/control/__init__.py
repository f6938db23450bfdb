"""Continuous control of the HDS loop: the hybrid force-velocity controller and its command.

Modules
-------
command
    :class:`~hds_pbd.control.command.TaskCommand`, the command u(t) (NumPy only).
hybrid
    The control law as plain functions and :class:`~hds_pbd.control.hybrid.HybridGains`
    (NumPy only).
controller_plant
    ``MakeScorbotControllerPlant``: the controller's contact-free model of the arm.
synthesis
    ``synthesise_commands``: per-event commands from the demonstrations (no Drake).
dec_policy
    The Discrete Event Controller's decisions, ``DecPolicy.step`` over the frozen
    ``DecState`` (no Drake).

The LeafSystems are :class:`hds_pbd.systems.hybrid_controller.HybridForceVelocityController`
and :class:`hds_pbd.systems.discrete_event_controller.DiscreteEventController`;
the diagram that wires the former to the plant is
:func:`hds_pbd.station.hybrid_control.MakeHybridControlDiagram` (still importable from the
old ``hds_pbd.control.diagram``).
The names below import no Drake; import the Drake-facing modules by name.
"""

from hds_pbd.control.command import TASK_AXES, TaskCommand
from hds_pbd.control.hybrid import HybridGains, IntegralState

__all__ = ["TASK_AXES", "HybridGains", "IntegralState", "TaskCommand"]
