"""Builds ``puzzles._native._shape_query``, the compiled overlap count of the placement probes
(cffi API mode).

Run by setuptools at install (``setup.py``'s extensions); ``puzzles.probes`` falls back to
pymunk's ``Space.shape_query``, with the same answers, when the module was not built.
"""

import os
from pathlib import Path

from cffi import FFI

ffibuilder = FFI()
ffibuilder.cdef("""
int shape_query_hits(void *space_shape_query, void *shape_get_sensor, void *space, void *shape,
                     int solids_only);
int shape_query_solids(void *space_shape_query, void *shape_get_sensor, void *space, void *shape,
                       void **out, int max);
""")
ffibuilder.set_source(
    "puzzles._native._shape_query",
    (Path(__file__).parent / "_shape_query.c").read_text(),
    extra_compile_args=[] if os.name == "nt" else ["-std=c99", "-O2"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
