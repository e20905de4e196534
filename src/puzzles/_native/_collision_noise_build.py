"""Builds ``puzzles._native._collision_noise``, the compiled collision-noise callback (cffi API
mode).

Run by setuptools at install (``setup.py``'s extensions); ``puzzles.noise.collisions`` falls back
to its Python callback, with identical rollouts, when the module was not built.
"""

import os
from pathlib import Path

from cffi import FFI

ffibuilder = FFI()
ffibuilder.cdef("""
typedef struct noise_state noise_state;
noise_state *noise_new(void *get_e, void *set_e, void *get_points, void *set_points,
                       double sd_e, double sd_dir, int copy_first_point, void *handle,
                       int block);
void noise_free(noise_state *s);
int noise_register(void *space, noise_state *s);
void noise_unregister(void *space, noise_state *s);
void *noise_pre_solve(void);
extern "Python" void noise_refill(void *handle, double *buffer, int n);
""")
ffibuilder.set_source(
    "puzzles._native._collision_noise",
    (Path(__file__).parent / "_collision_noise.c").read_text(),
    libraries=[] if os.name == "nt" else ["m"],
    # Python's float arithmetic rounds every product: no fused multiply-add here either.
    extra_compile_args=["/fp:precise"] if os.name == "nt" else ["-std=c99", "-O2",
                                                                 "-ffp-contract=off"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
