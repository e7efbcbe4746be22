"""The kinematic tree of a model: links in parent-first order, their joints and coordinates.

Link frames follow URDF: a link's frame is its parent joint's frame after the joint motion.
A named frame is (parent link, fixed placement). Every link is a frame too. Built from a spec
by :func:`modelgen.model.resolve.build_model`; nothing here refers back to the spec.
"""

from __future__ import annotations

from dataclasses import dataclass

from modelgen.model.types import Actuation, Coupling, Frame, Inertia, Joint, Scalar


@dataclass(frozen=True)
class Body:
    """A link of the tree.

    Parameters
    ----------
    index : int
        Its position in ``Tree.bodies`` (0: the base).
    name : str
        Link name.
    parent : int
        Index of the parent body (-1 for the base).
    joint : Joint or None
        The joint above it (None for the base).
    coordinate : int or None
        Its index into q (moving joints only).
    inertia : Inertia or None
        Its inertial parameters (None for a massless link).
    """

    index: int
    name: str
    parent: int
    joint: Joint | None
    coordinate: int | None
    inertia: Inertia | None = None


@dataclass(frozen=True)
class Tree:
    """A resolved robot: bodies, coordinates, frames, gravity, couplings and actuation.

    Parameters
    ----------
    bodies : tuple of Body
        Links in parent-first order.
    joint_names : tuple of str
        The moving joints, in q order.
    frames : dict of str to Frame
        Every frame selectable by name, links included.
    gravity : tuple of 3 Scalar
        Gravity in the base frame [m/s²].
    parameters : tuple of str
        Names of the entries of p, in order.
    couplings : tuple of Coupling
        Joints driven by other joints.
    actuation : Actuation or None
        Motor map, if the spec has one.
    """

    bodies: tuple[Body, ...]
    joint_names: tuple[str, ...]
    frames: dict[str, Frame]
    gravity: tuple[Scalar, Scalar, Scalar]
    parameters: tuple[str, ...] = ()
    couplings: tuple[Coupling, ...] = ()
    actuation: Actuation | None = None

    @property
    def nq(self) -> int:
        """Number of moving joints (the length of q)."""
        return len(self.joint_names)

    @property
    def moving_joints(self) -> tuple[Joint, ...]:
        """The moving joints, in q order."""
        return tuple(b.joint for b in self.bodies if b.coordinate is not None)

    @property
    def independent_joints(self) -> tuple[Joint, ...]:
        """The moving joints that no coupling drives, in q order."""
        coupled = {c.joint for c in self.couplings}
        return tuple(j for j in self.moving_joints if j.name not in coupled)

    def supports(self) -> list[int]:
        """Return each body's support.

        Returns
        -------
        list of int
            Per body, itself if its joint moves, else the nearest moving ancestor (0, the base,
            for links fixed to the base).
        """
        sup = [0]
        for b in self.bodies[1:]:
            sup.append(b.index if b.coordinate is not None else sup[b.parent])
        return sup

    def ancestors(self, body: int) -> list[int]:
        """Return the path from a body up to the base.

        Parameters
        ----------
        body : int
            Index of a body.

        Returns
        -------
        list of int
            Indices of ``body`` and its ancestors, child first (base excluded).
        """
        out = []
        while body > 0:
            out.append(body)
            body = self.bodies[body].parent
        return out


def body_index(tree: Tree, link: str) -> int:
    """Return the index of a link.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    link : str
        A link name.

    Returns
    -------
    int
        Its index in ``tree.bodies``; KeyError when there is no such link.
    """
    for b in tree.bodies:
        if b.name == link:
            return b.index
    raise KeyError(link)
