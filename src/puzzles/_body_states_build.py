"""Builds ``puzzles._body_states``, the compiled body-state reads and clock-step loop of
``puzzles.rollout`` (cffi API mode).

Run by setuptools at install (``setup.py``'s extensions); ``puzzles.rollout`` falls back to
pymunk's per-body calls, with identical rollouts, when the module was not built.
"""

import os
from pathlib import Path

from cffi import FFI

ffibuilder = FFI()
ffibuilder.cdef("""
typedef struct body_reader {
    void *position, *velocity, *angle, *angular_velocity;
} body_reader;
void read_states(const body_reader *r, int n, void **bodies, double *out);
int all_still(const body_reader *r, int n, void **bodies, double speed2, double angular);
typedef struct rollout_loop {
    void *space, *space_step, *is_sleeping;
    const double *substeps;
    int n_substeps, n_bodies;
    void **bodies;
    double clock_step, max_time, goal_duration, time_in;
    int stop_when_asleep, settle;
    double speed2, angular, settle_limit;
    volatile int events;
    double t, sim_time, still_since;
    int frozen, still;
    double *rows, *times;
    int capacity, count;
} rollout_loop;
int run_loop(rollout_loop *s, const body_reader *r);
""")
ffibuilder.set_source(
    "puzzles._body_states",
    (Path(__file__).parent / "_body_states.c").read_text(),
    libraries=[] if os.name == "nt" else ["m"],
    # Python's float arithmetic rounds every product: no fused multiply-add here either.
    extra_compile_args=["/fp:precise"] if os.name == "nt" else ["-std=c99", "-O2",
                                                                 "-ffp-contract=off"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
