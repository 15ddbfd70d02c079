"""The one compiled part: the exact solver's search (``ink/planners/_exact.c``). Optional: where
no C compiler is found the install goes on and ``ink.planners.exact`` uses its Python search."""

from setuptools import Extension, setup

setup(ext_modules=[Extension("ink.planners._exact", ["ink/planners/_exact.c"], extra_compile_args=["-O3"],
                             optional=True)])
