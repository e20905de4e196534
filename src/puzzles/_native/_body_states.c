/* A rollout's per-step work for puzzles.stepping, in C: the recorder's row per clock step, the
 * settle rule's "is everything still?" test, and the whole clock-step loop that uses them.
 *
 * A rollout reads every dynamic body's position, angle and velocity at every clock step;
 * through pymunk's cffi wrappers that is five calls and a tuple per body, which cost more than
 * Chipmunk's step of a small world. These loops do the same reads and the same comparisons in
 * C. The file must be compiled without floating-point contraction (no fused multiply-add), so
 * that vx * vx + vy * vy rounds as Python's float arithmetic does.
 *
 * Chipmunk's functions are reached through pointers taken from pymunk's own compiled module at
 * run time, as in _collision_noise.c, so this module links against nothing but libm.
 *
 * PHYRE's worlds add two things to every clock step, done here as puzzles.world.Simulation.step
 * does them in Python, operation for operation: Box2D's angular damping after each substep,
 * and the polled touch goal (puzzles.goals.PolledTouching) after the physics.
 */
#include <math.h>
#include <stdint.h>

typedef struct { double x, y; } vect;
typedef vect (*get_vect_fn)(void *body);
typedef double (*get_double_fn)(void *body);

/* cpBodyGetPosition, cpBodyGetVelocity, cpBodyGetAngle, cpBodyGetAngularVelocity. */
typedef struct body_reader {
    void *position, *velocity, *angle, *angular_velocity;
} body_reader;

/* Writes (x, y, angle, vx, vy) of each of the n bodies to out[5 * i ...]. */
void read_states(const body_reader *r, int n, void **bodies, double *out) {
    get_vect_fn position = (get_vect_fn)r->position, velocity = (get_vect_fn)r->velocity;
    get_double_fn angle = (get_double_fn)r->angle;
    for (int i = 0; i < n; i++) {
        vect p = position(bodies[i]), v = velocity(bodies[i]);
        double *row = out + 5 * i;
        row[0] = p.x;
        row[1] = p.y;
        row[2] = angle(bodies[i]);
        row[3] = v.x;
        row[4] = v.y;
    }
}

/* 1 if every body's squared speed is below speed2 and its angular speed below angular. */
int all_still(const body_reader *r, int n, void **bodies, double speed2, double angular) {
    get_vect_fn velocity = (get_vect_fn)r->velocity;
    get_double_fn angular_velocity = (get_double_fn)r->angular_velocity;
    for (int i = 0; i < n; i++) {
        vect v = velocity(bodies[i]);
        if (v.x * v.x + v.y * v.y >= speed2 || fabs(angular_velocity(bodies[i])) >= angular)
            return 0;
    }
    return 1;
}

typedef void (*space_step_fn)(void *space, double dt);
typedef unsigned char (*is_sleeping_fn)(void *body); /* Chipmunk's cpBool */
typedef void (*set_double_fn)(void *body, double value);

/* The state of puzzles.stepping.simulate's loop, shared with Python between calls of run_loop.
 * The goal timers stay in Python: Python sets time_in (the running timer's start, -1 for none)
 * before each call, and the world's goal callbacks set events when a timer may have changed
 * (they fire inside Chipmunk's step), which hands the rest of that clock step back to Python.
 * Python's goal callbacks read the clock from sim_time while the loop runs.
 *
 * A polled touch goal (polled = 1) is run here instead: its contact count is kept by Python's
 * contact callbacks, which write it to contacts as they fire inside Chipmunk's step; the loop
 * keeps the streak, its longest and time_in (the streak's start), and Python copies them back to
 * the tracker whenever run_loop returns; events are not needed then. The gap between two goal
 * balls (gap_a non-NULL) is computed as Python's, but C's hypot may differ from Python's
 * math.hypot in the last bit: a gap within gap_margin of the tolerance hands the poll to Python
 * (LOOP_POLL), which polls with its own gap and calls run_loop again with resume = 1 to finish
 * that clock step. */
typedef struct rollout_loop {
    void *space, *space_step, *is_sleeping;
    const double *substeps;
    int n_substeps, n_bodies;
    void **bodies;
    double clock_step, max_time, goal_duration, time_in;
    int stop_when_asleep, settle;
    double speed2, angular, settle_limit; /* the settle rule's thresholds */
    volatile int events;
    double t, sim_time, still_since;      /* the rollout's clock, the world's, a still streak's start */
    int frozen, still;
    double *rows, *times;                 /* capacity x n_bodies x 5 and capacity; NULL: no record */
    int capacity, count;
    double damping;                       /* angular damping per second; 0: none */
    void *set_angular_velocity;           /* cpBodySetAngularVelocity */
    int polled, steps, streak, longest, resume;
    volatile int contacts;
    void *gap_a, *gap_b;                  /* the two goal balls' bodies; NULL: no gap test */
    double gap_ra, gap_rb, tolerance, gap_margin;
} rollout_loop;

enum { LOOP_DONE = 0, LOOP_EVENT = 1, LOOP_FULL = 2, LOOP_POLL = 3 };

static int all_asleep(const rollout_loop *s) {
    is_sleeping_fn sleeping = (is_sleeping_fn)s->is_sleeping;
    for (int i = 0; i < s->n_bodies; i++)
        if (!sleeping(s->bodies[i]))
            return 0;
    return 1;
}

/* Goals' won test as puzzles.goals: max(duration - (time - t_in), 0) == 0 with a timer running;
 * a polled goal's, enough touching steps in a row. */
static int won(const rollout_loop *s) {
    if (s->polled)
        return s->streak >= s->steps;
    return s->time_in != -1.0 && s->goal_duration - (s->sim_time - s->time_in) <= 0.0;
}

/* Simulation._damp_rotation: every awake body's angular velocity times factor (a sleeping
 * body's is left alone: setting it would wake the body). */
static void damp_rotation(const rollout_loop *s, const body_reader *r, double factor) {
    get_double_fn angular_velocity = (get_double_fn)r->angular_velocity;
    is_sleeping_fn sleeping = (is_sleeping_fn)s->is_sleeping;
    set_double_fn set = (set_double_fn)s->set_angular_velocity;
    for (int i = 0; i < s->n_bodies; i++) {
        double w = angular_velocity(s->bodies[i]);
        if (w != 0.0 && !sleeping(s->bodies[i]))
            set(s->bodies[i], factor * w);
    }
}

/* Whether PolledTouching.poll would count this clock step as touching: 1 or 0, or -1 when the
 * balls' gap is too near the tolerance to be sure that Python's math.hypot agrees. */
static int touching(const rollout_loop *s, const body_reader *r) {
    if (s->contacts > 0)
        return 1;
    if (!s->gap_a)
        return 0;
    get_vect_fn position = (get_vect_fn)r->position;
    vect pa = position(s->gap_a), pb = position(s->gap_b);
    double gap = hypot(pa.x - pb.x, pa.y - pb.y) - s->gap_ra - s->gap_rb;
    if (fabs(gap - s->tolerance) <= s->gap_margin)
        return -1;
    return gap < s->tolerance;
}

/* PolledTouching.poll's bookkeeping, given whether the step touched. */
static void poll_touch(rollout_loop *s, int touch) {
    if (touch) {
        s->streak += 1;
        if (s->streak == 1)
            s->time_in = s->sim_time;
        if (s->streak > s->longest)
            s->longest = s->streak;
    } else {
        s->streak = 0;
        s->time_in = -1.0;
    }
}

static void record(rollout_loop *s, const body_reader *r, int frozen) {
    int width = 5 * s->n_bodies;
    double *row = s->rows + (long)s->count * width;
    if (frozen) {
        for (int k = 0; k < width; k++)
            row[k] = row[k - width];
    } else {
        read_states(r, s->n_bodies, s->bodies, row);
    }
    s->times[s->count++] = s->t;
}

/* The settle rule after a clock step, as puzzles.stepping: a still streak with no goal timer
 * running freezes the world once it has lasted settle_limit seconds. */
static void settle_step(rollout_loop *s, const body_reader *r) {
    if (s->time_in == -1.0 && all_still(r, s->n_bodies, s->bodies, s->speed2, s->angular)) {
        if (!s->still) {
            s->still = 1;
            s->still_since = s->t;
        }
        s->frozen = s->t - s->still_since >= s->settle_limit;
    } else {
        s->still = 0;
    }
}

/* Clock steps until the run ends (LOOP_DONE), a goal callback fired (LOOP_EVENT, after the
 * step's physics, record and sleep test; not for a polled goal), the record is full (LOOP_FULL,
 * before a step), or a polled goal's gap needs Python (LOOP_POLL, after the step's physics;
 * Python polls, then calls again with resume = 1 for the rest of the step). */
int run_loop(rollout_loop *s, const body_reader *r) {
    space_step_fn step = (space_step_fn)s->space_step;
    for (;;) {
        int frozen = s->frozen;
        if (s->resume) {
            s->resume = 0;
        } else {
            if (s->rows && s->count == s->capacity)
                return LOOP_FULL;
            s->events = 0;
            s->sim_time += s->clock_step;
            if (!frozen)
                for (int k = 0; k < s->n_substeps; k++) {
                    step(s->space, s->substeps[k]);
                    if (s->damping != 0.0)
                        damp_rotation(s, r, 1.0 / (1.0 + s->substeps[k] * s->damping));
                }
            if (s->polled) {
                int touch = touching(s, r);
                if (touch < 0)
                    return LOOP_POLL;
                poll_touch(s, touch);
            }
        }
        s->t += s->clock_step;
        if (s->rows)
            record(s, r, frozen);
        if (!s->frozen && s->stop_when_asleep && all_asleep(s))
            s->frozen = 1;
        if (s->events && !s->polled)
            return LOOP_EVENT;
        if (s->settle && !s->frozen)
            settle_step(s, r);
        if (won(s) || s->t >= s->max_time)
            return LOOP_DONE;
    }
}

/* A polled touch goal's contact callbacks (puzzles.world.Simulation's touch_begin and
 * touch_end, with the restitution threshold's bounce test), in C for the duration of run_loop.
 *
 * Python's callbacks count a contact when the two shapes' names are the goal's pair; here the
 * goal objects' shapes are listed by pointer instead, which names the same shapes. The count is
 * the loop's contacts, which Python copies back to the tracker whenever run_loop returns. The
 * bounce test makes Chipmunk's calls that Python's makes, with its arithmetic (no contraction),
 * so contacts slower than the threshold become inelastic exactly as there.
 *
 * touch_install swaps these callbacks into the world's collision handlers (Chipmunk's public
 * cpCollisionHandler struct, whose callbacks pymunk set), keeping what was there; touch_restore
 * puts it back, so that outside the loop (placement steps, removal at garbage collection)
 * pymunk's Python callbacks run as before. */
typedef struct { vect point_a, point_b; double distance; } contact_point;
typedef struct { int count; vect normal; contact_point points[2]; } contact_point_set;
typedef struct {
    uintptr_t type_a, type_b;
    void *begin, *pre_solve, *post_solve, *separate, *user_data;
} collision_handler;

typedef void (*arbiter_shapes_fn)(void *arbiter, void **a, void **b);
typedef void *(*shape_body_fn)(void *shape);
typedef contact_point_set (*point_set_fn)(void *arbiter);
typedef vect (*velocity_at_fn)(void *body, vect point);
typedef vect (*arbiter_vect_fn)(void *arbiter);
typedef void (*set_restitution_fn)(void *arbiter, double value);

typedef struct touch_goal {
    rollout_loop *loop;                   /* whose contacts the callbacks count */
    void **shapes_a, **shapes_b;          /* the goal objects' shapes */
    int n_a, n_b, any;                    /* any: the goal's second object is any other */
    double threshold;                     /* restitution threshold, px/s; 0: none */
    /* cpArbiterGetShapes, cpShapeGetBody, cpArbiterGetContactPointSet,
     * cpBodyGetVelocityAtWorldPoint, cpArbiterGetNormal, cpArbiterSetRestitution */
    void *arbiter_shapes, *shape_body, *point_set, *velocity_at, *normal, *set_restitution;
    int n_handlers;                       /* at most 4 */
    void *handlers[4];                    /* cpCollisionHandler pointers */
    void *saved[12];                      /* each one's begin, separate and user data */
} touch_goal;

static int has_shape(void *const *shapes, int n, const void *shape) {
    for (int i = 0; i < n; i++)
        if (shapes[i] == shape)
            return 1;
    return 0;
}

/* Touching._matches: a in (x, y) for "any", else {x, y} == {a, b}. */
static int touch_matches(const touch_goal *g, const void *x, const void *y) {
    int xa = has_shape(g->shapes_a, g->n_a, x), ya = has_shape(g->shapes_a, g->n_a, y);
    if (g->any)
        return xa || ya;
    return (xa && has_shape(g->shapes_b, g->n_b, y)) || (ya && has_shape(g->shapes_b, g->n_b, x));
}

/* Simulation._install_restitution_threshold's bounce test. */
static void bounce(const touch_goal *g, void *arbiter, void *a, void *b) {
    contact_point_set points = ((point_set_fn)g->point_set)(arbiter);
    if (!points.count)
        return;
    vect p = points.points[0].point_a;
    velocity_at_fn velocity = (velocity_at_fn)g->velocity_at;
    shape_body_fn body = (shape_body_fn)g->shape_body;
    vect va = velocity(body(a), p), vb = velocity(body(b), p);
    vect n = ((arbiter_vect_fn)g->normal)(arbiter);
    if (-((vb.x - va.x) * n.x + (vb.y - va.y) * n.y) < g->threshold)
        ((set_restitution_fn)g->set_restitution)(arbiter, 0.0);
}

static unsigned char touch_begin(void *arbiter, void *space, void *data) {
    const touch_goal *g = (const touch_goal *)data;
    void *a, *b;
    (void)space;
    ((arbiter_shapes_fn)g->arbiter_shapes)(arbiter, &a, &b);
    if (touch_matches(g, a, b))
        g->loop->contacts += 1;
    if (g->threshold != 0.0)
        bounce(g, arbiter, a, b);
    return 1;
}

static void touch_separate(void *arbiter, void *space, void *data) {
    const touch_goal *g = (const touch_goal *)data;
    void *a, *b;
    (void)space;
    ((arbiter_shapes_fn)g->arbiter_shapes)(arbiter, &a, &b);
    if (touch_matches(g, a, b) && g->loop->contacts > 0)
        g->loop->contacts -= 1; /* max(contacts - 1, 0) */
}

void touch_install(touch_goal *g) {
    for (int i = 0; i < g->n_handlers; i++) {
        collision_handler *h = (collision_handler *)g->handlers[i];
        g->saved[3 * i] = h->begin;
        g->saved[3 * i + 1] = h->separate;
        g->saved[3 * i + 2] = h->user_data;
        h->begin = (void *)touch_begin;
        h->separate = (void *)touch_separate;
        h->user_data = g;
    }
}

void touch_restore(touch_goal *g) {
    for (int i = 0; i < g->n_handlers; i++) {
        collision_handler *h = (collision_handler *)g->handlers[i];
        h->begin = g->saved[3 * i];
        h->separate = g->saved[3 * i + 1];
        h->user_data = g->saved[3 * i + 2];
    }
}
