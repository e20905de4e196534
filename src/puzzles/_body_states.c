/* Reads of body states for puzzles.rollout, in C: the recorder's row per clock step and the
 * settle rule's "is everything still?" test.
 *
 * A rollout reads every dynamic body's position, angle and velocity at every clock step;
 * through pymunk's cffi wrappers that is five calls and a tuple per body, which cost more than
 * Chipmunk's step of a small world. These loops do the same reads and the same comparisons in
 * C. The file must be compiled without floating-point contraction (no fused multiply-add), so
 * that vx * vx + vy * vy rounds as Python's float arithmetic does.
 *
 * Chipmunk's functions are reached through pointers taken from pymunk's own compiled module at
 * run time, as in _collision_noise.c, so this module links against nothing but libm.
 */
#include <math.h>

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
