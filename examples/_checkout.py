"""Lets the examples run from a source checkout as `python3 examples/NAME.py`.

softmanip's module is built for Debian's Python (/usr/bin/python3, with Debian's numpy, scipy,
matplotlib and dask). When `python3` on PATH is another interpreter without numpy (a pyenv or
conda shim), the example re-runs itself under /usr/bin/python3. When softmanip is not installed,
the build tree's package (build/python, made by scripts/build.sh) is used, and exported in
PYTHONPATH for subprocesses such as Dask workers.
"""

import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEBIAN_PYTHON = "/usr/bin/python3"

try:
    import numpy  # noqa: F401
except ImportError:
    if (os.access(DEBIAN_PYTHON, os.X_OK) and not os.environ.get("SOFTMANIP_EXAMPLE_REEXEC")
            and os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON)):
        os.environ["SOFTMANIP_EXAMPLE_REEXEC"] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    raise

try:
    import softmanip
except ImportError:
    build = str(ROOT / "build" / "python")
    sys.path.insert(0, build)
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [build, os.environ.get("PYTHONPATH")]))
    import softmanip  # noqa: F401
