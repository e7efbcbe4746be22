"""The kinematic tree of a spec: links in parent-first order, their joints and coordinates.

Link frames follow URDF: a link's frame is its parent joint's frame after the joint motion.
A named frame is (parent link, fixed placement). Every link is a frame too.
"""

from __future__ import annotations

from dataclasses import dataclass

from modelgen.spec.types import Frame, Joint, RobotSpec


@dataclass(frozen=True)
class Body:
    """Link ``name``; ``parent`` is the index of the parent body (-1 for the base)."""

    index: int
    name: str
    parent: int
    joint: Joint | None
    coordinate: int | None  # index into q (moving joints only)


@dataclass(frozen=True)
class Tree:
    spec: RobotSpec
    bodies: tuple[Body, ...]
    joint_names: tuple[str, ...]  # moving joints, in q order
    frames: dict[str, Frame]  # every frame selectable by name, links included

    @property
    def nq(self) -> int:
        return len(self.joint_names)

    def supports(self) -> list[int]:
        """Per body, its support: itself if its joint moves, else the nearest moving ancestor
        (0, the base, for links fixed to the base)."""
        sup = [0]
        for b in self.bodies[1:]:
            sup.append(b.index if b.coordinate is not None else sup[b.parent])
        return sup

    def ancestors(self, body: int) -> list[int]:
        """Indices of ``body`` and its ancestors, child first (base excluded)."""
        out = []
        while body > 0:
            out.append(body)
            body = self.bodies[body].parent
        return out


def build_tree(spec: RobotSpec) -> Tree:
    bodies = [Body(0, spec.base, -1, None, None)]
    index = {spec.base: 0}
    names = []
    for joint in spec.joints:
        coordinate = None
        if joint.type != "fixed":
            coordinate = len(names)
            names.append(joint.name)
        b = Body(len(bodies), joint.child, index[joint.parent], joint, coordinate)
        index[joint.child] = b.index
        bodies.append(b)
    frames = {b.name: Frame(b.name, b.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) for b in bodies}
    frames.update({f.name: f for f in spec.frames})
    return Tree(spec, tuple(bodies), tuple(names), frames)


def body_index(tree: Tree, link: str) -> int:
    for b in tree.bodies:
        if b.name == link:
            return b.index
    raise KeyError(link)
