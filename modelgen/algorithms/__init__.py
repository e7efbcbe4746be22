"""Rigid-body algorithms written once on CasADi SX (pure functions, one per file).

The same functions evaluate numerically when given floats through ``casadi.DM``-free
SX functions; Pinocchio provides the independent float reference.
"""
