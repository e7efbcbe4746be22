"""The model: a robot resolved from its spec, as the algorithms see it.

``types.py`` (joints, frames, inertias, friction, transmissions, limits, couplings, actuation),
``tree.py`` (bodies in parent-first order), ``symbols.py`` (q, qd, qdd, p), ``coordinates.py``
(joint, reduced, drive coordinate sets), ``limits.py``; ``resolve.py`` builds them from a
:class:`~modelgen.spec.types.RobotSpec` and is the only module here that reads spec types.
"""
