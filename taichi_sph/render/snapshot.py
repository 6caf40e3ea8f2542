"""What a picture is drawn from: one instant of the particles, from a frame file or a live run.

A frame's ``phase`` is either one name for every particle (``"water"``, what water-only runs
write) or an integer code per particle (0 water, 1 sediment; see
:mod:`taichi_sph.validation.interfaces`). Sediment particles may carry ``erodible`` (bool),
and the soil fields ``sigma`` (N×2×2, tension positive), ``sqrt_j2`` and ``plastic_strain``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config.schema import PHASE_CODE
from ..io.run_folder import RunFolderError, read_frame

PHASE_CODES = {**PHASE_CODE, "sediment": PHASE_CODE["soil"]}


@dataclass
class Snapshot:
    time: float
    x: np.ndarray                      # (N, 2) m
    phase: np.ndarray                  # (N,) int codes
    arrays: dict[str, np.ndarray] = field(default_factory=dict)   # v, p, rho, sigma, ...
    walls: np.ndarray | None = None    # (Ng, 2) m, where a lifted gate's ghosts are now

    @property
    def count(self) -> int:
        return int(self.x.shape[0])

    @classmethod
    def from_arrays(cls, time: float, phase, arrays: dict) -> "Snapshot":
        x = np.asarray(arrays["x"], dtype=float)
        if isinstance(phase, str) or np.ndim(phase) == 0:
            name = str(phase)
            if name not in PHASE_CODES:
                raise ValueError(f"frame phase {name!r}: expected one of {sorted(PHASE_CODES)}")
            codes = np.full(x.shape[0], PHASE_CODES[name], dtype=np.int8)
        else:
            codes = np.asarray(phase, dtype=np.int8)
        rest = {k: np.asarray(v) for k, v in arrays.items() if k not in ("x", "walls_x")}
        walls = np.asarray(arrays["walls_x"], dtype=float) if "walls_x" in arrays else None
        return cls(float(time), x, codes, rest, walls)

    @classmethod
    def load(cls, path: str | Path) -> "Snapshot":
        data = read_frame(path)
        time, phase = float(data.pop("time")), data.pop("phase")
        return cls.from_arrays(time, phase[()] if phase.ndim == 0 else phase, data)


def load_walls(run_dir: str | Path) -> np.ndarray:
    """Ghost particle positions of a run folder ((0, 2) if it has none)."""
    path = Path(run_dir, "walls.npy")
    if not path.exists():
        return np.zeros((0, 2))
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        raise RunFolderError(path, f"not a readable array ({type(err).__name__}: {err})") \
            from None
