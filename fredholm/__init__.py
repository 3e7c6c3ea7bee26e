"""fredholm: a reference validation and BRDF test suite for physically based renderers (the harness and CLI)."""

import os as _os

# numpy's OpenBLAS threads spin after each call and steal the cores PoCL renders on.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
