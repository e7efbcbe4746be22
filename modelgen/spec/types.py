"""The validated, source-independent description of a robot (YAML and URDF both load into it).

Units: metres, kilograms, kg·m², radians, N·m·s/rad (viscous), N·m (Coulomb, static).
Every numeric field is a :data:`~modelgen.spec.expr.Value` (a float or a parameter formula).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from modelgen.spec.expr import Value

JOINT_TYPES = ("revolute", "prismatic", "fixed")
TRANSMISSIONS = ("rigid", "elastic", "tendon")


@dataclass(frozen=True)
class Inertial:
    """Link inertial parameters: mass [kg], COM in the link frame [m], inertia about the COM
    in link-frame axes [kg·m²] as (ixx, iyy, izz, ixy, ixz, iyz)."""

    mass: Value
    com: tuple[Value, Value, Value]
    inertia: tuple[Value, Value, Value, Value, Value, Value]


@dataclass(frozen=True)
class Friction:
    """Joint friction: tau_f = viscous·qd + coulomb·sign(qd); ``static`` is the breakaway level."""

    viscous: Value = 0.0
    coulomb: Value = 0.0
    static: Value = 0.0


@dataclass(frozen=True)
class Transmission:
    """How the joint is driven: ``rigid``; ``elastic`` (stiffness [N·m/rad], motor_inertia
    [kg·m²], motor_damping [N·m·s/rad]); ``tendon`` (pretension [N·m], backlash [rad],
    stiffness [N·m/rad], friction [N·m])."""

    kind: str = "rigid"
    values: tuple[tuple[str, Value], ...] = ()

    def get(self, key: str, default: Value = 0.0) -> Value:
        return dict(self.values).get(key, default)


@dataclass(frozen=True)
class Limits:
    """Joint (or motor) limits, plain numbers: position ``lower`` < ``upper`` [rad or m], ``velocity``
    [rad/s or m/s] and ``effort`` [N·m or N] bounds on the magnitude; ±inf where none is given."""

    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf


@dataclass(frozen=True)
class Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[Value, Value, Value]
    rpy: tuple[Value, Value, Value]
    axis: tuple[float, float, float]
    friction: Friction = Friction()
    transmission: Transmission = Transmission()
    armature: Value = 0.0
    limits: Limits = Limits()


@dataclass(frozen=True)
class Frame:
    """A named frame rigidly attached to ``parent`` (a link) at (xyz, rpy)."""

    name: str
    parent: str
    xyz: tuple[Value, Value, Value]
    rpy: tuple[Value, Value, Value]


@dataclass(frozen=True)
class Coupling:
    """q[joint] = ratio · q[master] + offset (rad or m)."""

    joint: str
    master: str
    ratio: float
    offset: float = 0.0


@dataclass(frozen=True)
class Actuation:
    """Motor positions θ = A · q_ind over the listed independent joints (others: θ = q).

    ``matrix`` is square over ``joints``; the full map over every independent coordinate is
    block-identity elsewhere (see :func:`modelgen.model.coordinates.actuation_matrix`)."""

    joints: tuple[str, ...]
    matrix: tuple[tuple[float, ...], ...]
    motors: tuple[str, ...]
    motor_friction: tuple[Friction, ...] = ()
    motor_limits: tuple[Limits, ...] = ()  # per motor (empty: none given)


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot description. ``joints`` are in tree order (parents first)."""

    name: str
    source: str
    sha256: str
    parameters: dict[str, float]
    gravity: tuple[Value, Value, Value]
    base: str
    links: dict[str, Inertial | None]
    joints: tuple[Joint, ...]
    frames: tuple[Frame, ...]
    couplings: tuple[Coupling, ...] = ()
    actuation: Actuation | None = None
    kinematic_parameters: tuple[str, ...] = ()
    description: str = ""
    urdf: str | None = None
    urdf_base: str | None = None
    urdf_tip: str | None = None  # the link the frame 'tip' aliases: the first of urdf_tips, else the deepest leaf
    urdf_tips: tuple[str, ...] = ()  # the tips the spec names (empty: the whole tree below base moves)
    parameter_sets: dict[str, dict[str, float]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def moving_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.type != "fixed")

    @property
    def independent_joints(self) -> tuple[Joint, ...]:
        coupled = {c.joint for c in self.couplings}
        return tuple(j for j in self.moving_joints if j.name not in coupled)
