"""modelgen: robot specs to verified symbolic dynamics and generated code.

Pipeline: ``spec`` (load, validate) → ``model`` (the spec resolved once: tree, symbols,
coordinate sets, limits) → ``algorithms`` (kinematics, dynamics on CasADi SX) → ``ir`` (the one
intermediate representation, where CSE happens, and its passes) → ``derive`` (kernel families,
and the package description handed to the writers) → ``codegen`` (printers and package writers)
→ ``crosscheck`` (Pinocchio) → ``build``. The floors: "Layers of modelgen" in docs/developers.md.
"""

__version__ = "0.1.0"
