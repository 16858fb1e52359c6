"""Builds the hot loop's modules with Cython (docs/performance.md, "The compiled hot loop").

Pure-Python mode: each listed .py file is the one source of its module, and the .pxd file beside it
adds the C types. Where no C compiler is at hand the install still succeeds and the same modules
run interpreted (slower, with the same numbers). Everything else is in pyproject.toml.
"""

import os
import runpy
import time

from Cython.Build import cythonize
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HOT_LOOP = runpy.run_path("src/maneuver/hot_loop.py")["MODULES"]
# the cores this build may use: Cython translates, and the C compiler compiles, that many modules at once
JOBS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class BuildExt(build_ext):
    def finalize_options(self):
        super().finalize_options()
        if not self.parallel:  # `build_ext -j N` still chooses
            self.parallel = JOBS

    def build_extensions(self):
        if self.compiler.compiler_type == "unix":
            for ext in self.extensions:
                # no fused multiply-add: the compiled arithmetic rounds as the interpreted one does, so
                # both give the same bytes (GCC contracts a*b+c by default on targets with FMA)
                # -g0: no debug information (Python's own flags ask for it), which took 40 % of the compile
                # time; GCC's code is the same with or without it
                ext.extra_compile_args += ["-O2", "-g0", "-ffp-contract=off", "-Wno-maybe-uninitialized"]
        self._failed = set()
        super().build_extensions()
        # what was not built is not an output to install
        self.extensions = [ext for ext in self.extensions if ext.name not in self._failed]

    def build_extension(self, ext):
        # (not Extension's `optional`: setuptools' editable build ignores it) a module that cannot
        # be compiled runs interpreted, with the same results (maneuver/hot_loop.py)
        # one line a module as it starts and ends (pip shows them with -v): the compiler takes minutes
        print(f"maneuver: compiling {ext.name} ...", flush=True)
        t0 = time.monotonic()
        try:
            super().build_extension(ext)
        except Exception as e:  # noqa: BLE001 - any compiler failure
            print(f"warning: {ext.name} not compiled ({e}); it runs interpreted, about four times slower")
            self._failed.add(ext.name)
            return
        print(f"maneuver: compiled {ext.name} in {time.monotonic() - t0:.0f} s", flush=True)


extensions = [Extension(name, [f"src/{name.replace('.', '/')}.py"]) for name in HOT_LOOP]

setup(
    ext_modules=cythonize(extensions, language_level=3, nthreads=JOBS,  # not quiet: a line per module
                          compiler_directives={"binding": True, "embedsignature": True,
                                               "annotation_typing": False}),
    cmdclass={"build_ext": BuildExt},
)
