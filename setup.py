"""The compiled parts: the exact solver's search (``ink/planners/_exact.c``) and BWTS's strategic
rollouts (``ink/planners/_rollouts.c``). Optional: where no C compiler is found the install goes on
and ``ink.planners.exact`` / ``ink.planners.rollouts`` use their Python / numpy versions."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(f"ink.planners.{name}", [f"ink/planners/{name}.c"], extra_compile_args=["-O3"],
                             optional=True) for name in ("_exact", "_rollouts")])
