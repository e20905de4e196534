"""Builds ``puzzles._native._body_states``, the compiled body-state reads and clock-step loop of
``puzzles.stepping`` (cffi API mode).

Run by setuptools at install (``setup.py``'s extensions); ``puzzles.stepping`` falls back to
pymunk's per-body calls, with identical rollouts, when the module was not built.
"""

import os
import re
from pathlib import Path

from cffi import FFI

SOURCE = (Path(__file__).parent / "_body_states.c").read_text()
# The structs that Python fills are declared once, in the C source.
STRUCTS = "\n".join(re.findall(r"typedef struct \w+ \{.*?\} \w+;", SOURCE, flags=re.S))

ffibuilder = FFI()
ffibuilder.cdef(STRUCTS + """
void read_states(const body_reader *r, int n, void **bodies, double *out);
int all_still(const body_reader *r, int n, void **bodies, double speed2, double angular);
int run_loop(rollout_loop *s, const body_reader *r);
void touch_install(touch_goal *g);
void touch_restore(touch_goal *g);
""")
ffibuilder.set_source(
    "puzzles._native._body_states",
    SOURCE,
    libraries=[] if os.name == "nt" else ["m"],
    # Python's float arithmetic rounds every product: no fused multiply-add here either.
    extra_compile_args=["/fp:precise"] if os.name == "nt" else ["-std=c99", "-O2",
                                                                 "-ffp-contract=off"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
