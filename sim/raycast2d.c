/* The 2D caster's inner loops (sim/raycast2d.py builds and loads this file).

   Segments are rows (ax, ay, bx, by) of closed counter-clockwise outlines,
   so a ray's first hit is always on an edge that faces its origin: edges
   seen from behind and edges farther than max_range are skipped, and each
   remaining edge is intersected only with the beams inside its angular
   span from the origin, found in a table of the ascending beams (struct fan).
   Angles are compared as pseudo-angles (pseudo_angle below: exactly
   monotonic in the angle, no trigonometry), each edge's ends turned into
   the first beam's frame, where the beams' pseudo-angles are fixed for a
   fan. A beam inside the span crosses the edge's line within the edge, so
   only the range along the beam is left to compute:
       r = cross(e, a - o) / cross(e, d),  e = b - a, d the beam's direction.
   Plain IEEE arithmetic (no fast-math): the same inputs give the same
   ranges on every run. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

static const double EPS = 1e-9;   /* beams exactly on a span's ends count as inside it */

/* A value in [0, 4) increasing with the angle of (x, y) in [0, 2 pi):
   0 along +x, 1 along +y, 2 along -x, 3 along -y. */
static double pseudo_angle(double x, double y)
{
    const double p = y / (fabs(x) + fabs(y));
    if (x >= 0.0)
        return y >= 0.0 ? p : 4.0 + p;
    return 2.0 - p;
}

/* out[i] = pseudo_angle(c[i], s[i]): the beams' pseudo-angles in the first beam's frame. */
void pseudo_angles(const double *c, const double *s, int64_t n, double *out)
{
    for (int64_t i = 0; i < n; i++)
        out[i] = pseudo_angle(c[i], s[i]);
}

/* first index i in key[0..n) with key[i] >= x (n if none) */
static int64_t lower_bound(const double *key, int64_t n, double x)
{
    int64_t lo = 0, hi = n;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (key[mid] < x) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* A fan of n beams, as sim/raycast2d.py's _Beams holds it: key, cu, su as
   cast_beams takes them; table[c] = lower_bound(key, n, c * 4 / cells) for
   c in 0..cells, so the first beam of a span is a lookup and a step or two
   (a cell is narrower than the beams' spacing) where a binary search's
   mispredicted branches cost a third of a cast; range, hit, noise and out
   are noisy_scan's buffers. */
struct fan {
    int64_t n, cells;
    const double *key, *cu, *su;
    const int32_t *table;
    double *range;
    int32_t *hit;
    const float *noise;
    float *out;
};

void fan_table(const double *key, int64_t n, int64_t cells, int32_t *table)
{
    for (int64_t c = 0; c <= cells; c++)
        table[c] = (int32_t)lower_bound(key, n, (double)c * (4.0 / (double)cells));
}

/* lower_bound(key, n, x) by the table: its cell's first beam is at most that (cells
   are powers of two, so the cell's key is exact), the steps find it; NaN gives 0 as
   lower_bound does */
static int64_t first_beam(const struct fan *fan, double x)
{
    const double c = floor(x * ((double)fan->cells / 4.0));
    int64_t j = fan->table[!(c >= 0.0) ? 0 : (c > (double)fan->cells ? fan->cells : (int64_t)c)];
    while (j < fan->n && fan->key[j] < x)
        j++;
    return j;
}

#define BUCKETS 64

/* Ranges of the fan's n beams from (ox, oy): beam i points at angle0 + rel_i,
   with the rel_i ascending from 0 and spanning less than a full turn, (cu[i],
   su[i]) = (cos rel_i, sin rel_i) and key[i] = pseudo_angle(cu[i], su[i]).
   out[i]: range of the first hit within max_range, INFINITY if none;
   hit[i]: index of the segment hit, -1 if none (the lowest index where two
   segments tie, as at a corner).
   The edges that face o within range are visited nearest first (bucketed
   by their distance from o), and a beam that already hit nearer than an
   edge's nearest point skips that edge: no point of the edge can be its
   first hit. Indoors most edges within range are behind nearer walls, so
   this leaves most of the divisions out. */
void cast_beams(const double *seg, int64_t m, double ox, double oy, double angle0, const struct fan *fan,
                double max_range, double *out, int32_t *hit)
{
    const int64_t n = fan->n;
    const double *key = fan->key, *cu = fan->cu, *su = fan->su;
    const double c0 = cos(angle0), s0 = sin(angle0);
    const double r2 = max_range * max_range;
    for (int64_t i = 0; i < n; i++) {
        out[i] = INFINITY;
        hit[i] = -1;
    }
    if (m <= 0)
        return;
    int64_t *facing = malloc(2 * (size_t)m * sizeof *facing);   /* candidates, then them in bucket order */
    double *near = malloc((size_t)m * sizeof *near);
    unsigned char *bucket = malloc((size_t)m);
    if (!facing || !near || !bucket) {
        free(facing); free(near); free(bucket);
        return;
    }
    int64_t count[BUCKETS + 1] = {0}, nf = 0;
    for (int64_t k = 0; k < m; k++) {
        const double ax = seg[4 * k] - ox, ay = seg[4 * k + 1] - oy;     /* ends relative to o */
        const double bx = seg[4 * k + 2] - ox, by = seg[4 * k + 3] - oy;
        const double ex = bx - ax, ey = by - ay;
        const double f = ex * ay - ey * ax;                  /* cross(e, a - o) > 0: the edge faces o */
        if (!(f > 0.0))
            continue;
        double t = -(ax * ex + ay * ey) / (ex * ex + ey * ey);
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        const double qx = ax + t * ex, qy = ay + t * ey;
        const double q2 = qx * qx + qy * qy;
        if (q2 > r2)                                         /* no point of the edge within range */
            continue;
        near[k] = sqrt(q2);
        int b = (int)(near[k] / max_range * BUCKETS);
        bucket[k] = (unsigned char)(b < BUCKETS ? b : BUCKETS - 1);
        count[bucket[k] + 1]++;
        facing[nf++] = k;
    }
    for (int b = 0; b < BUCKETS; b++)
        count[b + 1] += count[b];
    int64_t *order = facing + m;
    for (int64_t i = 0; i < nf; i++)
        order[count[bucket[facing[i]]]++] = facing[i];
    for (int64_t i = 0; i < nf; i++) {
        const int64_t k = order[i];
        const double ax = seg[4 * k] - ox, ay = seg[4 * k + 1] - oy;
        const double bx = seg[4 * k + 2] - ox, by = seg[4 * k + 3] - oy;
        const double ex = bx - ax, ey = by - ay;
        const double f = ex * ay - ey * ax;
        const double d = near[k];
        /* a facing edge runs clockwise as seen from o: its span goes counter-clockwise from b to a */
        const double start = pseudo_angle(c0 * bx + s0 * by, c0 * by - s0 * bx);
        const double end = pseudo_angle(c0 * ax + s0 * ay, c0 * ay - s0 * ax);
        /* the span in beam keys; past the full turn it goes on from the first beam */
        const double lo[2] = {start - EPS, -INFINITY};
        const double hi[2] = {end >= start ? end + EPS : INFINITY, end + EPS};
        for (int part = 0; part < (end >= start ? 1 : 2); part++) {
            for (int64_t j = first_beam(fan, lo[part]); j < n && key[j] <= hi[part]; j++) {
                if (out[j] < d)
                    continue;
                const double dx = c0 * cu[j] - s0 * su[j], dy = s0 * cu[j] + c0 * su[j];
                const double r = f / (ex * dy - ey * dx);
                if (r > 0.0 && r <= max_range && (r < out[j] || (r == out[j] && k < hit[j]))) {
                    out[j] = r;
                    hit[j] = (int32_t)k;
                }
            }
        }
    }
    free(facing);
    free(near);
    free(bucket);
}

/* A scan as the LIDAR reports it (sim/lidar.py) into fan->out: cast_beams,
   then per beam float32(float32(noise_i * noise_m) + r_i) clamped to [0,
   max_range], and max_range + 1 where nothing was hit, in exactly the
   float32 and float64 steps numpy's whole-array version took (so the same
   draws give the same bytes). */
void noisy_scan(const double *seg, int64_t m, double ox, double oy, double angle0, const struct fan *fan,
                double max_range, float noise_m)
{
    const int64_t n = fan->n;
    const double *range = fan->range;
    const float *noise = fan->noise;
    float *out = fan->out;
    cast_beams(seg, m, ox, oy, angle0, fan, max_range, fan->range, fan->hit);
    const float hi = (float)max_range, miss = (float)(max_range + 1.0);
    for (int64_t i = 0; i < n; i++) {
        if (range[i] == INFINITY) {
            out[i] = miss;
            continue;
        }
        const float scaled = noise[i] * noise_m;
        float o = (float)((double)scaled + range[i]);
        o = o <= hi ? o : hi;                    /* np.minimum, np.maximum: the first on a tie */
        out[i] = o >= 0.0f ? o : 0.0f;
    }
}

/* The segments binned on a grid of square cells, for sight lines: cell (i, j)
   (column i from x0, row j from y0, inv_cell cells per metre) lists, in
   start[j * cols + i] .. start[j * cols + i + 1] of items, every segment
   whose bounding box, grown by GRID_PAD, reaches into it (sim/raycast2d.py
   builds it). Whether a sight line is blocked is whether any segment crosses
   it, whatever the order they are tried in, so trying only the segments of
   the cells the line passes through gives the answer trying all gave: a
   crossing the test finds lies within rounding (~1e-12 m) of both the line
   and the segment, far inside GRID_PAD, so its cell is visited and lists
   the segment. */
struct seg_grid {
    const double *seg;
    int64_t m;
    double x0, y0, inv_cell;
    int64_t cols, rows;
    const int32_t *start, *items;
};

static const double GRID_PAD = 1e-6;

static int64_t grid_cell(double v, double v0, double inv_cell, int64_t count)
{
    const double c = floor((v - v0) * inv_cell);
    return c < 0.0 ? 0 : (c > (double)(count - 1) ? count - 1 : (int64_t)c);
}

/* 1 when the open segment p q', q' = q moved margin towards p, crosses a
   segment (strictly inside p q', anywhere on the segment), else 0. The
   segments tried are those of the grid cells within GRID_PAD of the part of
   p q' in each column of cells. */
int sight_line_blocked(const struct seg_grid *g, double px, double py, double qx, double qy, double margin)
{
    const double *seg = g->seg;
    double dx = qx - px, dy = qy - py;
    const double len = fmax(hypot(dx, dy), 1e-12);
    dx -= dx / len * margin;
    dy -= dy / len * margin;
    const double lox = fmin(px, px + dx), hix = fmax(px, px + dx);
    const double loy = fmin(py, py + dy), hiy = fmax(py, py + dy);
    const double cell = 1.0 / g->inv_cell;
    const int64_t i0 = grid_cell(lox - GRID_PAD, g->x0, g->inv_cell, g->cols);
    const int64_t i1 = grid_cell(hix + GRID_PAD, g->x0, g->inv_cell, g->cols);
    for (int64_t i = i0; i <= i1; i++) {
        double ylo = loy, yhi = hiy;
        if (dx != 0.0) {
            /* the line's y over the column's x, widened by GRID_PAD in x: beyond the rounding of y */
            const double xa = fmax(lox, g->x0 + (double)i * cell) - GRID_PAD;
            const double xb = fmin(hix, g->x0 + (double)(i + 1) * cell) + GRID_PAD;
            const double ya = py + (xa - px) * (dy / dx), yb = py + (xb - px) * (dy / dx);
            ylo = fmax(fmin(ya, yb), loy);
            yhi = fmin(fmax(ya, yb), hiy);
        }
        const int64_t j0 = grid_cell(ylo - GRID_PAD, g->y0, g->inv_cell, g->rows);
        const int64_t j1 = grid_cell(yhi + GRID_PAD, g->y0, g->inv_cell, g->rows);
        for (int64_t j = j0; j <= j1; j++) {
            for (int32_t at = g->start[j * g->cols + i], end = g->start[j * g->cols + i + 1]; at < end; at++) {
                const int64_t k = g->items[at];
                const double ax = seg[4 * k], ay = seg[4 * k + 1], bx = seg[4 * k + 2], by = seg[4 * k + 3];
                if (fmax(ax, bx) < lox || fmin(ax, bx) > hix || fmax(ay, by) < loy || fmin(ay, by) > hiy)
                    continue;
                const double ex = bx - ax, ey = by - ay;
                const double denom = dx * ey - dy * ex;
                if (fabs(denom) <= 1e-12)
                    continue;
                const double wx = ax - px, wy = ay - py;
                const double s = (wx * ey - wy * ex) / denom;   /* along p q' */
                const double u = (wx * dy - wy * dx) / denom;   /* along the segment */
                if (s > 0.0 && s < 1.0 && u >= 0.0 && u <= 1.0)
                    return 1;
            }
        }
    }
    return 0;
}

/* sight_line_blocked for n lines p_i q_i; p, q: rows (x, y). */
void sight_blocked(const struct seg_grid *g, const double *p, const double *q, int64_t n, double margin,
                   uint8_t *blocked)
{
    for (int64_t i = 0; i < n; i++)
        blocked[i] = (uint8_t)sight_line_blocked(g, p[2 * i], p[2 * i + 1], q[2 * i], q[2 * i + 1], margin);
}
