"""Per-run logs as NumPy arrays, with save/load (npz).

One row per control instant t_k: ``t`` (N,), ``x`` / ``v`` (N, n) plant positions and
velocities at t_k (before the command computed at t_k acts), ``y_q`` / ``y_qd`` what the
controller measured, ``u`` (N, nu) the command applied over [t_k, t_{k+1}), ``cmd`` the command
the controller returned at t_k, and ``signals[name]`` (N, ...) the plant's internal signals and
measured extras (prefixed ``y.``).
"""

from __future__ import annotations

import json

import numpy as np

_CORE = ("t", "x", "v", "y_q", "y_qd", "u", "cmd")


class Log:
    """Rows of one simulation run, one per control instant, and its metadata.

    Core columns t, x, v, y_q, y_qd, u, cmd; ``signals`` holds named plant and sensor signals.
    After :meth:`finish` every column is an array attribute (``log.x`` (K, n_x)).

    Parameters
    ----------
    meta : dict or None
        Run settings (dt, control_period, integrator, seed, state_names, ...).
    """

    def __init__(self, meta: dict | None = None):
        self.meta = dict(meta or {})
        self._rows = {k: [] for k in _CORE}
        self._sig: dict[str, list] = {}
        self.arrays: dict[str, np.ndarray] | None = None

    def append(self, **row) -> None:
        """Append one row.

        Parameters
        ----------
        **row
            The core columns t, x, v, y_q, y_qd, u, cmd (arrays) and ``signals`` (dict name -> array).
        """
        for k in _CORE:
            self._rows[k].append(np.array(row[k], dtype=float))
        for name, val in row.get("signals", {}).items():
            self._sig.setdefault(name, []).append(np.array(val, dtype=float))

    def finish(self) -> Log:
        """Stack the rows into arrays.

        Returns
        -------
        Log
            self, with ``arrays`` set.
        """
        self.arrays = {k: np.array(v) for k, v in self._rows.items()}
        self.arrays.update({f"signal:{k}": np.array(v) for k, v in self._sig.items()})
        return self

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def signals(self) -> dict:
        """Named signals of the finished log (name -> (K, ...) array).

        Returns
        -------
        dict
            Plant signals and measured extras ('y.force', ...).
        """
        return {k[7:]: v for k, v in self.arrays.items() if k.startswith("signal:")}

    def save(self, path) -> None:
        """Write the log as a compressed .npz.

        Parameters
        ----------
        path : str or pathlib.Path
            Output file.
        """
        np.savez_compressed(path, __meta__=np.array(json.dumps(self.meta)), **self.arrays)

    @classmethod
    def load(cls, path) -> Log:
        """Read a log written by :meth:`save`.

        Parameters
        ----------
        path : str or pathlib.Path
            The .npz file.

        Returns
        -------
        Log
            The finished log.
        """
        with np.load(path, allow_pickle=False) as z:
            log = cls(json.loads(str(z["__meta__"])))
            log.arrays = {k: z[k] for k in z.files if k != "__meta__"}
        return log

    def equals(self, other: Log) -> bool:
        """Check bitwise equality of every array (determinism checks).

        Parameters
        ----------
        other : Log
            A finished log.

        Returns
        -------
        bool
            True when both logs hold the same arrays, bit for bit.
        """
        a, b = self.arrays, other.arrays
        return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
