"""modelgen: robot specs to verified symbolic dynamics and generated code.

Pipeline: ``spec`` (load, validate) → ``model`` (tree and symbols) → ``algorithms``
(kinematics, dynamics on CasADi SX) → ``ir`` (the one intermediate representation,
where CSE happens) → ``codegen`` (printers) → ``crosscheck`` (Pinocchio) → ``build``.
"""

__version__ = "0.1.0"
