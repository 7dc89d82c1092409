"""Paper B's robot description (``cdpr/robots/paperB*.toml``) as FMI parameters.

One table per group says each parameter's name, unit, description and where its value sits in a
robot description; the components declare their groups from it (start values from the bundled
robot) and :mod:`orchestrator.studies.paper_b` writes parameter sets (``.ssv``) from it for the other
robots. Names follow the paper: proximal anchors ``A_i`` (the winches, or the fixed anchors of the
conventional scheme), distal anchors ``b_i`` (end-effector frame), pulley offsets ``v_ci`` from the
carriage point (eq. 4). Cables 1-2 run over the lower carriage, 3-4 over the upper one (Section 2.1).
"""
from cdpr.carriage import carriage_model

ROUTING = (0, 0, 1, 1)          # carriage of each cable: lower, lower, upper, upper
CARRIAGES = ("lower", "upper")
SCHEMES = ("passive_carriages", "conventional")
CABLE_MODELS = ("elastic", "rigid")
POSITIVE = {"minimum": 0.0, "strict": True}
NONNEGATIVE = {"minimum": 0.0}


def _anchors(robot):
    return robot["cables"].get("winches", robot["cables"].get("anchors"))


def _offsets(robot):
    return robot["cables"].get("pulley_offsets", [[0.0, 0.0]] * 4)


def _carriages(robot, key, default):
    return [c[key] for c in robot["carriages"]] or [default, default]


def _travel(robot, end):
    return [c["travel"][end] for c in robot["carriages"]] or [0.0, 0.0]


# name, unit, description, value in a robot description, bounds
GEOMETRY = (
    ("g", "m/s2", "Gravity acceleration, along -y (vertical plane)", lambda r: -r["gravity"][1], {}),
    ("m_e", "kg", "End-effector mass m_e", lambda r: r["end_effector"]["mass"], POSITIVE),
    ("A_x", "m", "Proximal anchor A_i, x: the winch, or the fixed anchor", lambda r: [a[0] for a in _anchors(r)], {}),
    ("A_y", "m", "Proximal anchor A_i, y: the winch, or the fixed anchor", lambda r: [a[1] for a in _anchors(r)], {}),
    ("b_x", "m", "Distal anchor b_i, x, end-effector frame",
     lambda r: [b[0] for b in r["cables"]["distal_anchors"]], {}),
    ("b_y", "m", "Distal anchor b_i, y, end-effector frame",
     lambda r: [b[1] for b in r["cables"]["distal_anchors"]], {}),
    ("guide_y", "m", "Height of the lower and upper guide (passive carriages)",
     lambda r: _carriages(r, "guide_y", 0.0), {}),
    ("v_x", "m", "Pulley centre offset v_ci from the carriage point, x (eq. 4)", lambda r: [v[0] for v in _offsets(r)], {}),
    ("v_y", "m", "Pulley centre offset v_ci from the guide, y (eq. 4)", lambda r: [v[1] for v in _offsets(r)], {}),
    ("r_p", "m", "Passive pulley radius r_p", lambda r: r["cables"].get("pulley_radius", 0.0), NONNEGATIVE),
    ("r_w", "m", "Winch radius r_w", lambda r: r["winches"]["drum_radius"], POSITIVE),
    ("EA", "N", "Cable axial stiffness EA (elastic cables)", lambda r: r["cables"]["axial_stiffness"], POSITIVE),
)
DYNAMICS = (
    ("I_e", "kg.m2", "End-effector inertia I_e", lambda r: r["end_effector"]["inertia"], POSITIVE),
    ("J", "kg.m2", "Motor/winch inertia J_i", lambda r: r["winches"]["inertia"], POSITIVE),
    ("b_m", "N.m.s", "Motor viscous friction b_m,i", lambda r: r["winches"]["damping"], NONNEGATIVE),
    ("c_a", "N.s/m", "Cable axial damping (elastic cables)", lambda r: r["cables"]["axial_damping"], NONNEGATIVE),
)
# the controller's model of the motors (PIDOffset, feedforward 2)
MOTOR = tuple((name, unit, f"{description}, in the controller's motor model (feedforward 2)", value, bounds)
              for name, unit, description, value, bounds in DYNAMICS if name in ("J", "b_m"))
LIMITS = (
    ("T_min", "N", "Lowest cable tension allowed", lambda r: r["cables"]["tension_min"], NONNEGATIVE),
    ("T_max", "N", "Highest cable tension allowed", lambda r: r["cables"]["tension_max"], NONNEGATIVE),
    ("x_min", "m", "Carriage travel, lowest position (lower, upper)", lambda r: _travel(r, 0), {}),
    ("x_max", "m", "Carriage travel, highest position (lower, upper)", lambda r: _travel(r, 1), {}),
)
CARRIAGE = (
    ("m_c", "kg", "Carriage mass m_c (lower, upper)", lambda r: _carriages(r, "mass", 1.0), POSITIVE),
    ("b_c", "N.s/m", "Carriage viscous friction b_c (lower, upper)", lambda r: _carriages(r, "damping", 0.0),
     NONNEGATIVE),
    ("x_min", "m", "Guide limit, lowest carriage position (lower, upper)", lambda r: _travel(r, 0), {}),
    ("x_max", "m", "Guide limit, highest carriage position (lower, upper)", lambda r: _travel(r, 1), {}),
)
GAINS = (
    ("Kp", "N.m/rad", "Proportional gain K_p per motor", lambda r: [r["controller"]["kp"]] * 4, NONNEGATIVE),
    ("Ki", "N.m/(rad.s)", "Integral gain K_i per motor", lambda r: [r["controller"]["ki"]] * 4, NONNEGATIVE),
    ("Kd", "N.m.s/rad", "Derivative gain K_d per motor", lambda r: [r["controller"]["kd"]] * 4, NONNEGATIVE),
    ("r_w", "m", "Winch radius r_w (the offset torque is r_w T_o*)", lambda r: r["winches"]["drum_radius"], POSITIVE),
)


def declare(component, table, robot):
    """Declare the Real parameters of ``table`` on ``component``, start values from ``robot``."""
    for name, unit, description, value, bounds in table:
        component.parameter(name, value(robot), unit, description, **bounds)


def values(table, robot):
    """``{name: (value, unit)}`` of ``table`` for ``robot`` (a list value for an array parameter)."""
    return {name: (value(robot), unit) for name, unit, _, value, _ in table}


def declare_robot(component, robot):
    """Declare the scheme, the cable model and :data:`GEOMETRY` (what the statics need)."""
    component.choice_parameter("scheme", robot["scheme"], SCHEMES, "passive_carriages (the novel scheme, "
                               "Figure 1b) or conventional (cables straight from fixed anchors, Figure 1a)")
    component.choice_parameter("cable_model", "elastic", CABLE_MODELS, "elastic (EA, axial damping; tension 0 "
                               "when slack) or rigid (inextensible; conventional scheme only)")
    declare(component, GEOMETRY, robot)


def robot_model(component, travel, tension_range, dynamics=None):
    """The :class:`cdpr.carriage.CarriageModel` of the declared parameters.

    Parameters
    ----------
    component : fmus.base.Component
        With :func:`declare_robot`'s parameters.
    travel : sequence of (float, float)
        Carriage travel per carriage (m); it also fixes on which side of its winch each pulley runs.
    tension_range : (float, float)
        ``T_min, T_max`` (N).
    dynamics : dict, optional
        :data:`DYNAMICS` values by name; without it they are NaN, for components that only solve
        statics.

    Carriage masses never enter: the guides are horizontal, gravity vertical, and the carriage
    dynamics are the CarriageDynamics component's.
    """
    c = component
    nan = float("nan")
    dynamics = dynamics or {"I_e": nan, "J": [nan] * 4, "b_m": [nan] * 4, "c_a": nan}
    anchors = [[x, y] for x, y in zip(c.A_x, c.A_y)]
    robot = {
        "scheme": c.scheme,
        "gravity": [0.0, -c.g],
        "end_effector": {"mass": c.m_e, "inertia": dynamics["I_e"]},
        "carriages": [{"guide_y": y, "mass": 0.0, "damping": 0.0, "travel": list(span)}
                      for y, span in zip(c.guide_y, travel)] if c.scheme == "passive_carriages" else [],
        "cables": {
            "distal_anchors": [[x, y] for x, y in zip(c.b_x, c.b_y)],
            "carriage": list(ROUTING), "winches": anchors, "anchors": anchors,
            "pulley_offsets": [[x, y] for x, y in zip(c.v_x, c.v_y)], "pulley_radius": c.r_p,
            "tension_min": tension_range[0], "tension_max": tension_range[1],
            "axial_stiffness": c.EA, "axial_damping": dynamics["c_a"],
        },
        "winches": {"inertia": list(dynamics["J"]), "damping": list(dynamics["b_m"]), "drum_radius": c.r_w},
    }
    return carriage_model(robot)
