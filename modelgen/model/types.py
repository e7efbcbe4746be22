"""Model-level types: a robot after its spec is resolved against the parameter symbols.

Every physical quantity is a :data:`Scalar`: a float (a literal of the spec) or a CasADi SX
expression of the parameter vector p (a parameter or formula of the spec). The algorithms read
only these types; :func:`modelgen.model.resolve.build_model` makes them from a
:class:`~modelgen.spec.types.RobotSpec`, once.

Units: metres, kilograms, kg·m², radians, N·m·s/rad (viscous), N·m (Coulomb, static, effort).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

Scalar = float | ca.SX  # a literal, or an SX expression of the parameters p


@dataclass(frozen=True)
class Inertia:
    """Inertial parameters of a link, in its frame.

    Parameters
    ----------
    mass : Scalar
        Mass [kg].
    com : tuple of 3 Scalar
        Centre of mass (x, y, z) in the link frame [m].
    inertia : tuple of 6 Scalar
        Inertia about the centre of mass in link axes (ixx, iyy, izz, ixy, ixz, iyz) [kg·m²].
    """

    mass: Scalar
    com: tuple[Scalar, Scalar, Scalar]
    inertia: tuple[Scalar, Scalar, Scalar, Scalar, Scalar, Scalar]


@dataclass(frozen=True)
class Friction:
    """Friction on one coordinate: τ_f = viscous·q̇ + coulomb·sign(q̇).

    Parameters
    ----------
    viscous : Scalar
        Viscous coefficient [N·m·s/rad or N·s/m].
    coulomb : Scalar
        Coulomb level [N·m or N].
    static : Scalar
        Breakaway level [N·m or N] (used by simulators for sticking, not by the model).
    """

    viscous: Scalar = 0.0
    coulomb: Scalar = 0.0
    static: Scalar = 0.0


@dataclass(frozen=True)
class Transmission:
    """How a joint is driven.

    Parameters
    ----------
    kind : str
        "rigid", "elastic" (stiffness [N·m/rad], motor_inertia [kg·m²], motor_damping
        [N·m·s/rad]) or "tendon" (pretension [N·m], backlash [rad], stiffness [N·m/rad],
        friction [N·m]).
    values : tuple of (str, Scalar)
        The named values of the kind.
    """

    kind: str = "rigid"
    values: tuple[tuple[str, Scalar], ...] = ()

    def get(self, key: str, default: Scalar = 0.0) -> Scalar:
        """Return the value named ``key``.

        Parameters
        ----------
        key : str
            A key of the transmission kind, e.g. "stiffness".
        default : Scalar
            Returned when the transmission does not list ``key``.

        Returns
        -------
        Scalar
            The value (float or SX of p).
        """
        return dict(self.values).get(key, default)


@dataclass(frozen=True)
class Limits:
    """Limits of one coordinate, plain numbers (±inf where none is given).

    Parameters
    ----------
    lower, upper : float
        Position range [rad or m].
    velocity : float
        Bound on the rate magnitude [rad/s or m/s].
    effort : float
        Bound on the force magnitude [N·m or N].
    """

    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf


@dataclass(frozen=True)
class Joint:
    """The joint above a link: its fixed origin in the parent and its motion.

    Parameters
    ----------
    name : str
        Joint name.
    type : str
        "revolute", "prismatic" or "fixed".
    xyz : tuple of 3 Scalar
        Origin position in the parent link frame [m].
    rpy : tuple of 3 Scalar
        Origin rotation [rad], R = Rz(yaw)·Ry(pitch)·Rx(roll).
    axis : tuple of 3 float
        Unit motion axis in the joint frame.
    friction : Friction
        Joint friction.
    transmission : Transmission
        How the joint is driven.
    armature : Scalar
        Reflected rotor inertia [kg·m² or kg].
    limits : Limits
        Joint limits.
    """

    name: str
    type: str
    xyz: tuple[Scalar, Scalar, Scalar]
    rpy: tuple[Scalar, Scalar, Scalar]
    axis: tuple[float, float, float]
    friction: Friction = Friction()
    transmission: Transmission = Transmission()
    armature: Scalar = 0.0
    limits: Limits = Limits()


@dataclass(frozen=True)
class Frame:
    """A named frame rigidly attached to a link.

    Parameters
    ----------
    name : str
        Frame name.
    parent : str
        The link it is attached to.
    xyz : tuple of 3 Scalar
        Position in the link frame [m].
    rpy : tuple of 3 Scalar
        Rotation [rad], R = Rz(yaw)·Ry(pitch)·Rx(roll).
    """

    name: str
    parent: str
    xyz: tuple[Scalar, Scalar, Scalar]
    rpy: tuple[Scalar, Scalar, Scalar]


@dataclass(frozen=True)
class Coupling:
    """A joint driven by another: q[joint] = ratio · q[master] + offset.

    Parameters
    ----------
    joint : str
        The driven joint.
    master : str
        The joint that drives it (independent).
    ratio : float
        Gear ratio (dimensionless).
    offset : float
        Offset [rad or m].
    """

    joint: str
    master: str
    ratio: float
    offset: float = 0.0


@dataclass(frozen=True)
class Actuation:
    """Motor positions θ = A · q_ind over the listed independent joints (the others: θ = q).

    The full map over every independent coordinate is
    :func:`modelgen.model.coordinates.actuation_matrix`.

    Parameters
    ----------
    joints : tuple of str
        The independent joints the motors drive.
    matrix : tuple of tuple of float
        A, square over ``joints`` (row r: motor ``motors[r]``).
    motors : tuple of str
        Motor names.
    motor_friction : tuple of Friction
        Friction per motor (empty: none given).
    motor_limits : tuple of Limits
        Limits per motor (empty: none given).
    """

    joints: tuple[str, ...]
    matrix: tuple[tuple[float, ...], ...]
    motors: tuple[str, ...]
    motor_friction: tuple[Friction, ...] = ()
    motor_limits: tuple[Limits, ...] = ()
