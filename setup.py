"""The compiled parts: the exact solver's search (``ink/planners/_exact.c``), BWTS's strategic
rollouts (``ink/planners/_rollouts.c``) and BWTS's tree search (``ink/planners/_bwts.c``). Optional:
where no C compiler is found the install goes on and ``ink.planners.exact`` / ``rollouts`` / ``bwts``
use their Python / numpy versions."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(f"ink.planners.{name}", [f"ink/planners/{name}.c"], extra_compile_args=["-O3"],
                             optional=True) for name in ("_exact", "_rollouts", "_bwts")])
