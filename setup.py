"""`pip install .` of the Python module nrmf (pyproject.toml): CMake builds the extension for the
Python running pip, in $NRMF_PIP_BUILD_DIR or build/pip-pyXY, and the package takes the built
module, its .py files and the shipped model (docs/python.md)."""
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.environ.get("NRMF_PIP_BUILD_DIR") or os.path.join(ROOT, "build", f"pip-py{sys.version_info[0]}{sys.version_info[1]}")
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
            subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                                   f"-DPython_EXECUTABLE={sys.executable}", "-DNRMF_BUILD_TESTS=OFF"])
        subprocess.check_call(["cmake", "--build", build, "--target", "nrmf_python", "-j", str(os.cpu_count() or 1)])
        built = os.path.join(build, "python", "nrmf")
        module = next(f for f in os.listdir(built) if f.startswith("_nrmf") and f.endswith(".so"))
        out = os.path.dirname(self.get_ext_fullpath(ext.name))
        os.makedirs(out, exist_ok=True)
        shutil.copy2(os.path.join(built, module), os.path.join(out, os.path.basename(self.get_ext_fullpath(ext.name))))
        # The shipped model travels with the package, so an installed nrmf finds it anywhere.
        shutil.copy2(os.path.join(ROOT, "models", "nrmf.h5"), os.path.join(out, "nrmf.h5"))


setup(packages=["nrmf"], package_dir={"nrmf": "python/nrmf"}, ext_modules=[Extension("nrmf._nrmf", sources=[])],
      cmdclass={"build_ext": CMakeBuild}, zip_safe=False)
