"""The diagnosis figures' data as one file: what the diagnosis node hands the replay, so the
replay draws the figures without diagnosing the record a second time.

One ``.npz`` (numpy's zip of plain arrays; read with ``allow_pickle=False``): every array of
``workflow.diagnose.diagnosis_plot_data`` under ``<section>/<key>``, and the rest (the final
model's label, the mismatch windows, any scalar) as JSON in the string array ``__meta__``.
Written under a temporary name and renamed: a reader sees the whole file or none.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

META = "__meta__"


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not plain data")


def write_figure_data(path: Path, pd: dict[str, dict[str, Any]], label: str) -> Path:
    """Write ``pd`` (``diagnosis_plot_data``: sections of arrays and plain values) and the
    final model's ``label`` to ``path`` atomically; returns ``path``."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {"label": label, "sections": {}}
    for section, values in pd.items():
        plain = meta["sections"].setdefault(section, {})
        for key, value in values.items():
            if isinstance(value, np.ndarray):
                if value.dtype.hasobject:  # would need pickle to load
                    raise TypeError(f"{section}.{key}: an object array is not plain data")
                arrays[f"{section}/{key}"] = value
            else:
                plain[key] = value
    arrays[META] = np.array(json.dumps(meta, default=_plain))
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:  # a file object: np.savez would append .npz to a name
        np.savez(f, **arrays)
    os.replace(tmp, path)
    return path


def read_figure_data(path: Path) -> tuple[dict[str, dict[str, Any]], str]:
    """The ``(pd, label)`` that :func:`write_figure_data` wrote (lists where it had tuples)."""
    with np.load(Path(path), allow_pickle=False) as z:
        meta = json.loads(str(z[META]))
        pd = {section: dict(values) for section, values in meta["sections"].items()}
        for name in z.files:
            if name != META:
                section, key = name.split("/", 1)
                pd.setdefault(section, {})[key] = z[name]
    return pd, meta["label"]
