"""Builds the hot loop's modules with Cython (docs/performance.md, "The compiled hot loop").

Pure-Python mode: each listed .py file is the one source of its module, and the .pxd file beside it
adds the C types. Where no C compiler is at hand the install still succeeds and the same modules
run interpreted (slower, with the same numbers). Everything else is in pyproject.toml.
"""

import runpy

from Cython.Build import cythonize
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HOT_LOOP = runpy.run_path("src/maneuver/hot_loop.py")["MODULES"]


class BuildExt(build_ext):
    def build_extensions(self):
        if self.compiler.compiler_type == "unix":
            for ext in self.extensions:
                # no fused multiply-add: the compiled arithmetic rounds as the interpreted one does, so
                # both give the same bytes (GCC contracts a*b+c by default on targets with FMA)
                ext.extra_compile_args += ["-O2", "-ffp-contract=off", "-Wno-maybe-uninitialized"]
        self._failed = set()
        super().build_extensions()
        # what was not built is not an output to install
        self.extensions = [ext for ext in self.extensions if ext.name not in self._failed]

    def build_extension(self, ext):
        # (not Extension's `optional`: setuptools' editable build ignores it) a module that cannot
        # be compiled runs interpreted, with the same results (maneuver/hot_loop.py)
        try:
            super().build_extension(ext)
        except Exception as e:  # noqa: BLE001 - any compiler failure
            print(f"warning: {ext.name} not compiled ({e}); it runs interpreted, about four times slower")
            self._failed.add(ext.name)


extensions = [Extension(name, [f"src/{name.replace('.', '/')}.py"]) for name in HOT_LOOP]

setup(
    ext_modules=cythonize(extensions, language_level=3, quiet=True,
                          compiler_directives={"binding": True, "embedsignature": True,
                                               "annotation_typing": False}),
    cmdclass={"build_ext": BuildExt},
)
