"""The pip build of hyservo (pyproject.toml): CMake builds the library, the command-line tool and
the Python module, and installs them into the package folder, which is their prefix: the wheel
holds hyservo/*.py, hyservo/_hyservo*.so, hyservo/bin/hyservo, hyservo/lib/libhyservo.so.* and
libhyservo_core.so.*, hyservo/lib/hyservo/hyservo_fmu.so and
hyservo/share/hyservo/{scenarios,tools}. The command-line tool is reached through the `hyservo`
entry point (hyservo/_cli.py). HYSERVO_CMAKE_ARGS adds CMake options (for example
-DHYSERVO_ARCH=x86-64-v3)."""
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def project_version():
    """The version of CMakeLists.txt's project(), the one place it is written."""
    text = (ROOT / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*hyservo\s+VERSION\s+([0-9.]+)", text)
    if m is None:
        raise RuntimeError("setup.py: no `project(hyservo VERSION x.y.z` in CMakeLists.txt")
    return m.group(1)


class CMakeBuild(build_ext):
    """Configures, builds and installs the CMake project into the package folder of build_lib."""

    def run(self):
        package = Path(self.get_ext_fullpath("hyservo._hyservo")).resolve().parent
        tree = Path(self.build_temp).resolve() / "cmake"
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(tree), "-DCMAKE_BUILD_TYPE=Release",
            "-DHYSERVO_BUILD_TESTS=OFF", "-DHYSERVO_BUILD_BENCHMARKS=OFF",
            "-DHYSERVO_REQUIRE_PYTHON=ON", "-DPython3_EXECUTABLE=" + sys.executable,
            "-DCMAKE_INSTALL_LIBDIR=lib", "-DHYSERVO_PYTHON_PACKAGE_DIR=.",
            # A unity build (files compiled in batches): the same code in about half the time.
            "-DCMAKE_UNITY_BUILD=ON",
        ] + shlex.split(os.environ.get("HYSERVO_CMAKE_ARGS", ""))
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", str(tree), "-j", jobs], check=True)
        subprocess.run(["cmake", "--install", str(tree), "--prefix", str(package)], check=True)
        self.keep_what_runs(package)

    @staticmethod
    def keep_what_runs(package):
        """Drops what only a C++ consumer uses (headers, the CMake package, the docs), and keeps
        one file of each library under its soname (a wheel cannot hold symbolic links)."""
        for sub in ("include", "lib/cmake", "share/doc"):
            shutil.rmtree(package / sub, ignore_errors=True)
        lib = package / "lib"
        for name in ("libhyservo.so", "libhyservo_core.so"):
            real = next(p for p in lib.glob(name + "*") if not p.is_symlink())
            soname = lib / (name + "." + ".".join(project_version().split(".")[:2]))
            for p in lib.glob(name + "*"):
                if p != real:
                    p.unlink()
            real.rename(soname)


(ROOT / "build" / "pip").mkdir(parents=True, exist_ok=True)  # egg_info wants it to exist
setup(
    version=project_version(),
    ext_modules=[Extension("hyservo._hyservo", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build/pip"}, "egg_info": {"egg_base": "build/pip"}},
)
