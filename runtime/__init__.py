"""Runtime: controllers from the papers and a simulator that verifies them.

Imports only NumPy, SciPy and the generated model packages (never modelgen, SymPy or CasADi).
"""
