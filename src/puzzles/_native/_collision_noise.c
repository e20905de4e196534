/* The collision-noise pre_solve callback of puzzles.noise.collisions, in C.
 *
 * Chipmunk calls a pre_solve callback for every contact pair at every substep, so a Python
 * callback dominates a noisy rollout's time. This one does the same arithmetic as
 * puzzles.noise.collisions's Python callback, in the same order, on the same normal draws: the draws
 * are served from a buffer that Python fills from the rollout's numpy Generator, in blocks of
 * the same size as the Python path's, so the two give bit-identical rollouts. The file must
 * be compiled without floating-point contraction (no fused multiply-add), which would round
 * differently from Python's float arithmetic.
 *
 * Chipmunk's functions are reached through pointers taken from pymunk's own compiled module
 * at run time, so this module links against nothing but libm. The callback finds its state
 * by the cpSpace it is called for (pymunk keeps the handler's user data for itself).
 */
#include <math.h>
#include <stdlib.h>

typedef struct { double x, y; } vect;
typedef struct {
    int count;
    vect normal;
    struct { vect point_a, point_b; double distance; } points[2];
} contact_point_set;

typedef double (*get_restitution_fn)(void *arbiter);
typedef void (*set_restitution_fn)(void *arbiter, double value);
typedef contact_point_set (*get_points_fn)(void *arbiter);
typedef void (*set_points_fn)(void *arbiter, contact_point_set *set);

static void noise_refill(void *handle, double *buffer, int n);  /* extern "Python" (cffi) */

typedef struct noise_state {
    get_restitution_fn get_e;
    set_restitution_fn set_e;
    get_points_fn get_points;
    set_points_fn set_points;
    double sd_e, sd_dir;
    int copy_first_point;
    void *handle;        /* the numpy Generator, for noise_refill */
    int block, next;     /* buffer size and the index of the next unused draw */
    double *buffer;
} noise_state;

noise_state *noise_new(void *get_e, void *set_e, void *get_points, void *set_points,
                       double sd_e, double sd_dir, int copy_first_point, void *handle,
                       int block) {
    noise_state *s = calloc(1, sizeof(noise_state));
    if (s == NULL) return NULL;
    s->buffer = malloc(sizeof(double) * (size_t)block);
    if (s->buffer == NULL) { free(s); return NULL; }
    s->get_e = (get_restitution_fn)get_e;
    s->set_e = (set_restitution_fn)set_e;
    s->get_points = (get_points_fn)get_points;
    s->set_points = (set_points_fn)set_points;
    s->sd_e = sd_e;
    s->sd_dir = sd_dir;
    s->copy_first_point = copy_first_point;
    s->handle = handle;
    s->block = block;
    s->next = block;  /* empty: the first draw fills it, as the Python path draws lazily */
    return s;
}

void noise_free(noise_state *s) {
    if (s == NULL) return;
    free(s->buffer);
    free(s);
}

static double standard_normal(noise_state *s) {
    if (s->next == s->block) {
        noise_refill(s->handle, s->buffer, s->block);
        s->next = 0;
    }
    return s->buffer[s->next++];
}

/* ---- which state belongs to which space ------------------------------------------------ */
#define MAX_SPACES 4096
static void *spaces[MAX_SPACES];
static noise_state *states[MAX_SPACES];
static int n_spaces = 0;

int noise_register(void *space, noise_state *s) {
    for (int i = 0; i < n_spaces; i++)
        if (spaces[i] == space) { states[i] = s; return 1; }
    if (n_spaces == MAX_SPACES) return 0;
    spaces[n_spaces] = space;
    states[n_spaces] = s;
    n_spaces++;
    return 1;
}

void noise_unregister(void *space, noise_state *s) {
    for (int i = 0; i < n_spaces; i++)
        if (spaces[i] == space && states[i] == s) {
            n_spaces--;
            spaces[i] = spaces[n_spaces];
            states[i] = states[n_spaces];
            return;
        }
}

static noise_state *lookup(void *space) {
    for (int i = n_spaces - 1; i >= 0; i--)
        if (spaces[i] == space) return states[i];
    return NULL;
}

/* ---- the callback ---------------------------------------------------------------------- */
static unsigned char pre_solve(void *arbiter, void *space, void *data) {
    (void)data;
    noise_state *s = lookup(space);
    if (s == NULL) return 1;
    if (s->sd_e > 0) {
        double e = s->get_e(arbiter);
        for (int i = 0; i < 100; i++) {  /* acceptance >= 1/2 per draw */
            double noisy = e + s->sd_e * standard_normal(s);
            if (noisy >= 0) { s->set_e(arbiter, noisy); break; }
        }
    }
    if (s->sd_dir > 0) {
        double theta = s->sd_dir * standard_normal(s);
        double c = cos(theta), sn = sin(theta);
        contact_point_set set = s->get_points(arbiter);
        double nx = set.normal.x, ny = set.normal.y;
        set.normal.x = nx * c - ny * sn;
        set.normal.y = nx * sn + ny * c;
        if (s->copy_first_point)
            for (int i = 1; i < set.count; i++) set.points[i] = set.points[0];
        s->set_points(arbiter, &set);
    }
    return 1;
}

void *noise_pre_solve(void) { return (void *)pre_solve; }
