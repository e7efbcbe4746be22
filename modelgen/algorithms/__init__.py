"""Rigid-body algorithms written once on CasADi SX (pure functions, one per file).

They take the model (:class:`~modelgen.model.tree.Tree` and the types of
:mod:`modelgen.model.types`, whose values are floats or SX of p) and SX symbols, never the spec.
The same functions evaluate numerically when given floats through ``casadi.DM``-free
SX functions; Pinocchio provides the independent float reference.
"""
