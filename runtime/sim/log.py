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
    def __init__(self, meta: dict | None = None):
        self.meta = dict(meta or {})
        self._rows = {k: [] for k in _CORE}
        self._sig: dict[str, list] = {}
        self.arrays: dict[str, np.ndarray] | None = None

    def append(self, **row) -> None:
        for k in _CORE:
            self._rows[k].append(np.array(row[k], dtype=float))
        for name, val in row.get("signals", {}).items():
            self._sig.setdefault(name, []).append(np.array(val, dtype=float))

    def finish(self) -> "Log":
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
        return {k[7:]: v for k, v in self.arrays.items() if k.startswith("signal:")}

    def save(self, path) -> None:
        np.savez_compressed(path, __meta__=np.array(json.dumps(self.meta)), **self.arrays)

    @classmethod
    def load(cls, path) -> "Log":
        with np.load(path, allow_pickle=False) as z:
            log = cls(json.loads(str(z["__meta__"])))
            log.arrays = {k: z[k] for k in z.files if k != "__meta__"}
        return log

    def equals(self, other: "Log") -> bool:
        """Bitwise equality of every array (determinism checks)."""
        a, b = self.arrays, other.arrays
        return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
