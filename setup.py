"""pip install of the Python module: `python3 -m pip install --no-build-isolation .` (docs/python.md).

Builds the extension softmanip._core with the project's own CMake (only the library and the
module; Release) in build-pip/ (or $SOFTMANIP_PIP_BUILD_DIR), then installs it with the
pure-Python package python/softmanip. The dependencies come from Debian (scripts/setup.sh):
python3-numpy and, for hessian / plot / examples/sweep.py, python3-scipy, python3-matplotlib and
python3-dask + python3-distributed; pip is not asked to fetch any.
"""

import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = pathlib.Path(os.environ.get("SOFTMANIP_PIP_BUILD_DIR", ROOT / "build-pip"))
        subprocess.check_call([
            "cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
            f"-DPython3_EXECUTABLE={sys.executable}", "-DSOFTMANIP_BUILD_PYTHON=ON",
            "-DSOFTMANIP_BUILD_CLI=OFF", "-DSOFTMANIP_BUILD_VIEWER=OFF", "-DSOFTMANIP_BUILD_TESTS=OFF",
            "-DSOFTMANIP_BUILD_BENCH=OFF", "-DSOFTMANIP_BUILD_VALIDATION=OFF",
        ])
        subprocess.check_call(["cmake", "--build", str(build), "-j", str(os.cpu_count() or 2),
                               "--target", "softmanip_python"])
        built = sorted((build / "python" / "softmanip").glob("_core*.so"))
        if not built:
            raise RuntimeError(f"the CMake build did not produce softmanip/_core*.so in {build}")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built[0], target)


setup(
    name="softmanip",
    version="0.1.0",
    description="2D soft-body FEM statics, dynamics and manipulation (Python module of softmanip)",
    packages=["softmanip"],
    package_dir={"softmanip": "python/softmanip"},
    ext_modules=[CMakeExtension("softmanip._core")],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    zip_safe=False,
)
