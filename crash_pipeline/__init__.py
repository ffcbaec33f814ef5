"""crash_pipeline: from a recorded vehicle crash test to a validated lumped physical model.

Stable Python API (docs/commands.md)::

    from crash_pipeline import read_test, cfc_filter, iso18571_rating
"""

import os

# The numerics here are many small matrices (an SVD of 850 x 24 per Gauss-Newton step): a
# multi-threaded BLAS is no faster on them and, on a loaded 2-core machine, measured 400x
# slower (151 ms vs 0.35 ms per SVD). One thread unless the user says otherwise; this must run
# before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from crash_pipeline.errors import CrashInputError  # noqa: E402

__all__ = ["CrashInputError", "cfc_filter", "iso18571_rating", "read_test"]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("crash_pipeline")
    except PackageNotFoundError:  # run from a source tree without installing
        return "0+unknown"


__version__ = _version()


def __getattr__(name: str):
    # The core modules load lazily so that `import crash_pipeline` stays cheap for the nodes.
    if name == "read_test":
        from crash_pipeline.io.bag_reader import read_test

        return read_test
    if name == "cfc_filter":
        from crash_pipeline.core.cfc import cfc_filter

        return cfc_filter
    if name == "iso18571_rating":
        from crash_pipeline.core.iso18571 import iso18571_rating

        return iso18571_rating
    raise AttributeError(f"module 'crash_pipeline' has no attribute {name!r}")
