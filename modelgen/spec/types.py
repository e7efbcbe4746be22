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
    """Link inertial parameters.

    Parameters
    ----------
    mass : Value
        Mass [kg].
    com : tuple of Value
        Centre of mass in the link frame [m], shape (3,).
    inertia : tuple of Value
        Inertia about the COM in link-frame axes [kg·m²] as (ixx, iyy, izz, ixy, ixz, iyz).
    """

    mass: Value
    com: tuple[Value, Value, Value]
    inertia: tuple[Value, Value, Value, Value, Value, Value]


@dataclass(frozen=True)
class Friction:
    """Joint friction: tau_f = viscous·qd + coulomb·sign(qd); ``static`` is the breakaway level.

    Parameters
    ----------
    viscous : Value, optional
        Viscous coefficient [N·m·s/rad or N·s/m].
    coulomb : Value, optional
        Coulomb level [N·m or N].
    static : Value, optional
        Breakaway (static) level [N·m or N].
    """

    viscous: Value = 0.0
    coulomb: Value = 0.0
    static: Value = 0.0


@dataclass(frozen=True)
class Transmission:
    """How the joint is driven.

    ``rigid``; ``elastic`` (stiffness [N·m/rad], motor_inertia [kg·m²], motor_damping [N·m·s/rad]);
    ``tendon`` (pretension [N·m], backlash [rad], stiffness [N·m/rad], friction [N·m]).

    Parameters
    ----------
    kind : str, optional
        ``rigid``, ``elastic`` or ``tendon``.
    values : tuple of tuple of (str, Value), optional
        (name, value) of each of the kind's parameters.
    """

    kind: str = "rigid"
    values: tuple[tuple[str, Value], ...] = ()

    def get(self, key: str, default: Value = 0.0) -> Value:
        """The transmission parameter ``key``, or ``default`` when not given.

        Parameters
        ----------
        key : str
            Parameter name, e.g. ``stiffness``.
        default : Value, optional
            Value when ``key`` is not given.

        Returns
        -------
        Value
            The parameter's value.
        """
        return dict(self.values).get(key, default)


@dataclass(frozen=True)
class Limits:
    """Joint (or motor) limits, plain numbers; ±inf where none is given.

    Parameters
    ----------
    lower : float, optional
        Lower position limit [rad or m], ``lower`` < ``upper``.
    upper : float, optional
        Upper position limit [rad or m].
    velocity : float, optional
        Bound on the velocity's magnitude [rad/s or m/s].
    effort : float, optional
        Bound on the effort's magnitude [N·m or N].
    """

    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf


@dataclass(frozen=True)
class Joint:
    """One joint of the tree, with its child link's attachment, friction, transmission and limits.

    Parameters
    ----------
    name : str
        Joint name.
    type : str
        One of ``JOINT_TYPES``: revolute, prismatic or fixed.
    parent : str
        Parent link.
    child : str
        Child link.
    xyz : tuple of Value
        Origin of the joint frame in the parent link frame [m], shape (3,).
    rpy : tuple of Value
        Orientation of the joint frame (roll, pitch, yaw) [rad], R = Rz·Ry·Rx (URDF convention).
    axis : tuple of float
        Unit axis in the joint frame, shape (3,).
    friction : Friction, optional
        Joint friction.
    transmission : Transmission, optional
        How the joint is driven.
    armature : Value, optional
        Reflected rotor inertia added to M's diagonal [kg·m² or kg].
    limits : Limits, optional
        Joint limits.
    """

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
    """A named frame rigidly attached to ``parent`` (a link) at (xyz, rpy).

    Parameters
    ----------
    name : str
        Frame name.
    parent : str
        The link it is attached to.
    xyz : tuple of Value
        Its origin in the link frame [m], shape (3,).
    rpy : tuple of Value
        Its orientation (roll, pitch, yaw) [rad].
    """

    name: str
    parent: str
    xyz: tuple[Value, Value, Value]
    rpy: tuple[Value, Value, Value]


@dataclass(frozen=True)
class Coupling:
    """q[joint] = ratio · q[master] + offset (rad or m).

    Parameters
    ----------
    joint : str
        The coupled (dependent) joint.
    master : str
        The joint it follows.
    ratio : float
        The ratio.
    offset : float, optional
        The offset [rad or m].
    """

    joint: str
    master: str
    ratio: float
    offset: float = 0.0


@dataclass(frozen=True)
class Actuation:
    """Motor positions θ = A · q_ind over the listed independent joints (others: θ = q).

    ``matrix`` is square over ``joints``; the full map over every independent coordinate is
    block-identity elsewhere (see :func:`modelgen.model.coordinates.actuation_matrix`).

    Parameters
    ----------
    joints : tuple of str
        The independent joints the motors drive.
    matrix : tuple of tuple of float
        A, square over ``joints``.
    motors : tuple of str
        Motor names, one per row of A.
    motor_friction : tuple of Friction, optional
        Friction per motor (empty: none given).
    motor_limits : tuple of Limits, optional
        Limits per motor (empty: none given).
    """

    joints: tuple[str, ...]
    matrix: tuple[tuple[float, ...], ...]
    motors: tuple[str, ...]
    motor_friction: tuple[Friction, ...] = ()
    motor_limits: tuple[Limits, ...] = ()  # per motor (empty: none given)


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot description. ``joints`` are in tree order (parents first).

    Parameters
    ----------
    name : str
        Model name.
    source : str
        The spec path as shown to the user.
    sha256 : str
        sha256 of the spec file.
    parameters : dict of str to float
        Parameter name → default value.
    gravity : tuple of Value
        Gravity in the base frame [m/s²], shape (3,).
    base : str
        Base link.
    links : dict of str to (Inertial or None)
        Link name → its inertial (None: massless).
    joints : tuple of Joint
        The joints, parents first.
    frames : tuple of Frame
        Named frames (every link is a frame too).
    couplings : tuple of Coupling, optional
        Joint couplings (YAML couplings or URDF mimics).
    actuation : Actuation or None, optional
        The motor map, None without actuation.
    kinematic_parameters : tuple of str, optional
        Parameters treated as uncertain kinematics (adaptive Jacobian regressor Y^k).
    description : str, optional
        Free-text description.
    urdf : str or None, optional
        The URDF the spec names, as written (None: a hand-written spec).
    urdf_base : str or None, optional
        The ``base`` key of a URDF spec as given.
    urdf_tip : str or None, optional
        The link the frame 'tip' aliases: the first of urdf_tips, else the deepest leaf.
    urdf_tips : tuple of str, optional
        The tips the spec names (empty: the whole tree below base moves).
    parameter_sets : dict of str to dict, optional
        Set name → full parameter values (the set's overrides of the defaults applied).
    warnings : tuple of str, optional
        Warnings found while checking the spec.
    """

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
