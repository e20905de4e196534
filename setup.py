# The project is described in pyproject.toml; this file only adds the compiled parts of
# puzzles (cffi, in puzzles._native), which pyproject.toml cannot declare: the collision-noise
# callback of puzzles.noise, the overlap count of puzzles.probes and the body-state reads and
# clock-step loop of puzzles.stepping. All are optional: without a C compiler the package
# installs and uses the Python paths, which give the same results, more slowly.
import sys
from pathlib import Path

from setuptools import setup

sys.path.insert(0, str(Path(__file__).parent / "src" / "puzzles" / "_native"))
import _body_states_build  # noqa: E402
import _collision_noise_build  # noqa: E402
import _shape_query_build  # noqa: E402

extensions = [module.ffibuilder.distutils_extension(tmpdir="build/cffi", verbose=False)
              for module in (_collision_noise_build, _shape_query_build, _body_states_build)]
for extension in extensions:
    extension.optional = True
setup(ext_modules=extensions)
