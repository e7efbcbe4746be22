"""Simulator for verification: plants, friction, sensors, integrators, logs."""
