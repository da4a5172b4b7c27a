"""sroc — singularity-robust operational-space control of serial manipulators.

Python bindings of the sroc Rust library (Oetomo & Ang 2009): robot models, kinematics,
dynamics and singularity identification on numpy arrays, the task-space controllers, and the
scenario files of ``sroc simulate``.

>>> import sroc
>>> robot = sroc.Robot.load("puma560")
>>> q = robot.pose("qz")                      # q = 0: wrist lock
>>> robot.singularities(q).active
['wrist']
>>> ctl = sroc.SrOsc(robot)
>>> tau, diag = ctl.tick(q, [0.0] * 6, sroc.TaskReference.hold(robot, q))
>>> diag.task_rank                             # the wrist's lost direction is removed
5

SI units and radians; 6-vectors are ``[v; ω]``; poses and Jacobians are in the base frame.
Errors are ``sroc.SrocError`` subclasses (themselves ``ValueError``) carrying the library's
message.
"""

from . import _sroc
from ._sroc import (  # noqa: F401  (re-exported)
    Controller,
    Diagnostics,
    DynamicsError,
    Limits,
    Measures,
    ModelError,
    OptionsError,
    Preview,
    Recorder,
    Robot,
    RobotFileError,
    Scenario,
    ScenarioError,
    Singularities,
    SingularityDecl,
    SingularityEntry,
    SrocError,
    TaskReference,
    builtin_robots,
    controller_names,
    controller_options,
    controller_summary,
    simulate,
)

__version__ = _sroc.__version__


def _options_doc(name):
    rows = controller_options(name)
    width = max(len(f"{k}={v}") for k, v, _ in rows)
    return "\n".join(f"    {f'{k}={v}':<{width}}  {meaning}" for k, v, meaning in rows)


def _controller_class(class_name, name):
    summary, kind = controller_summary(name)
    doc = (
        f"{class_name}(robot, **options): the '{name}' controller — {summary}.\n\n"
        f"Commands joint {'torques (N·m)' if kind == 'torque' else 'velocities (rad/s)'}. "
        "``tick(q, qd, reference)`` returns ``(command, diagnostics)``; "
        "``tick_command(q, qd, reference)`` the command alone.\n\n"
        "Options (keyword arguments; the defaults shown are read from sroc's option structs,\n"
        "the one source of defaults and ranges; bad values raise sroc.OptionsError):\n\n"
        f"{_options_doc(name)}\n"
    )

    def __new__(cls, robot, **options):
        return Controller.__new__(cls, robot, name, **options)

    __new__.__doc__ = f"Build the '{name}' controller on ``robot`` with ``options`` (see the class help)."
    return type(class_name, (Controller,), {"__doc__": doc, "__new__": __new__, "__module__": "sroc", "NAME": name})


Osc = _controller_class("Osc", "osc")
OscDls = _controller_class("OscDls", "osc-dls")
SrOsc = _controller_class("SrOsc", "sr-osc")
SrOscSvd = _controller_class("SrOscSvd", "sr-osc-svd")
SrRmrc = _controller_class("SrRmrc", "sr-rmrc")
DlsRmrc = _controller_class("DlsRmrc", "dls-rmrc")

#: The controller classes by registered name.
CONTROLLERS = {c.NAME: c for c in (Osc, OscDls, SrOsc, SrOscSvd, SrRmrc, DlsRmrc)}

__all__ = [
    "Controller", "Osc", "OscDls", "SrOsc", "SrOscSvd", "SrRmrc", "DlsRmrc", "CONTROLLERS",
    "Robot", "Limits", "Measures", "Singularities", "SingularityDecl", "SingularityEntry",
    "TaskReference", "Preview", "Diagnostics", "Scenario", "Recorder", "simulate",
    "builtin_robots", "controller_names", "controller_options", "controller_summary",
    "SrocError", "ModelError", "OptionsError", "RobotFileError", "ScenarioError", "DynamicsError",
]
