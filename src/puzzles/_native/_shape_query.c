/* Overlap queries of puzzles.probes' placement probes, in C.
 *
 * pymunk's Space.shape_query calls back into Python for every shape the query shape touches
 * and builds a ContactPointSet for it, while a probe only asks whether anything (or anything
 * solid) was touched, hundreds of thousands of times per benchmark. This runs the same
 * Chipmunk query (cpSpaceShapeQuery) with a C callback that counts the hits, or lists the solid
 * ones (the noisy scenes' contact test asks which objects a moved object touches).
 *
 * Chipmunk's functions are reached through pointers taken from pymunk's own compiled module at
 * run time, as in _collision_noise.c, so this module links against nothing.
 */

typedef void (*query_func)(void *shape, void *points, void *data);
typedef unsigned char (*space_shape_query_fn)(void *space, void *shape, query_func func,
                                              void *data);
typedef unsigned char (*shape_get_sensor_fn)(void *shape);

typedef struct {
    shape_get_sensor_fn get_sensor;
    int solids_only;
    int hits;
} hit_count;

static void count_hit(void *shape, void *points, void *data) {
    hit_count *count = data;
    (void)points;
    if (!count->solids_only || !count->get_sensor(shape)) count->hits++;
}

/* The number of shapes of `space` that `shape` touches (Chipmunk calls the callback only for
 * pairs with contact points), sensors left out when `solids_only`. */
int shape_query_hits(void *space_shape_query, void *shape_get_sensor, void *space, void *shape,
                     int solids_only) {
    hit_count count = {(shape_get_sensor_fn)shape_get_sensor, solids_only, 0};
    ((space_shape_query_fn)space_shape_query)(space, shape, count_hit, &count);
    return count.hits;
}

typedef struct {
    shape_get_sensor_fn get_sensor;
    void **out;
    int max;
    int n;
} hit_list;

static void list_hit(void *shape, void *points, void *data) {
    hit_list *list = data;
    (void)points;
    if (list->get_sensor(shape)) return;
    if (list->n < list->max) list->out[list->n] = shape;
    list->n++;
}

/* The solid (non-sensor) shapes of `space` that `shape` touches, in Chipmunk's order: the first
 * `max` are written to `out`; returns how many there were (more than `max`: call again with
 * room for all). */
int shape_query_solids(void *space_shape_query, void *shape_get_sensor, void *space, void *shape,
                       void **out, int max) {
    hit_list list = {(shape_get_sensor_fn)shape_get_sensor, out, max, 0};
    ((space_shape_query_fn)space_shape_query)(space, shape, list_hit, &list);
    return list.n;
}
