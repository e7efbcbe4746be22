"""Controllers, one file each; all follow :class:`runtime.sim.api.Controller`."""
