/* The 2D caster's inner loops (sim/raycast2d.py builds and loads this file).

   Segments are rows (ax, ay, bx, by) of closed counter-clockwise outlines,
   so a ray's first hit is always on an edge that faces its origin: edges
   seen from behind and edges farther than max_range are skipped, and each
   remaining edge is intersected only with the beams inside its angular
   span from the origin (found by binary search in the ascending beam
   angles). A beam inside the span crosses the edge's line within the edge,
   so only the range along the beam is left to compute:
       r = cross(e, a - o) / cross(e, d),  e = b - a, d the beam's direction.
   Plain IEEE arithmetic (no fast-math): the same inputs give the same
   ranges on every run. */
#include <math.h>
#include <stdint.h>

static const double TWO_PI = 6.283185307179586476925286766559;
static const double EPS = 1e-9;   /* beams exactly on a span's ends count as inside it */

/* first index i in rel[0..n) with rel[i] >= x (n if none) */
static int64_t lower_bound(const double *rel, int64_t n, double x)
{
    int64_t lo = 0, hi = n;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (rel[mid] < x) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* Ranges of n beams from (ox, oy): beam i points at angle0 + rel[i], with
   rel ascending from 0 and spanning less than a full turn, and (cu[i], su[i])
   = (cos rel[i], sin rel[i]). out[i]: range of the first hit within
   max_range, INFINITY if none; hit[i]: index of the segment hit, -1 if none
   (the lowest index where two segments tie, as at a corner). */
void cast_beams(const double *seg, int64_t m, double ox, double oy, double angle0,
                const double *rel, const double *cu, const double *su, int64_t n,
                double max_range, double *out, int32_t *hit)
{
    const double c0 = cos(angle0), s0 = sin(angle0);
    const double r2 = max_range * max_range;
    for (int64_t i = 0; i < n; i++) {
        out[i] = INFINITY;
        hit[i] = -1;
    }
    for (int64_t k = 0; k < m; k++) {
        const double ax = seg[4 * k], ay = seg[4 * k + 1], bx = seg[4 * k + 2], by = seg[4 * k + 3];
        const double ex = bx - ax, ey = by - ay;
        const double f = ex * (ay - oy) - ey * (ax - ox);   /* cross(e, a - o) > 0: the edge faces o */
        if (!(f > 0.0))
            continue;
        const double px = ox - ax, py = oy - ay, ee = ex * ex + ey * ey;
        double t = (px * ex + py * ey) / ee;
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        const double qx = px - t * ex, qy = py - t * ey;
        if (qx * qx + qy * qy > r2)                          /* no point of the edge within range */
            continue;
        const double tha = atan2(ay - oy, ax - ox), thb = atan2(by - oy, bx - ox);
        double span = fmod(thb - tha + M_PI, TWO_PI);
        if (span < 0.0) span += TWO_PI;
        span -= M_PI;                                        /* signed, |span| < pi */
        double start = fmod((span >= 0.0 ? tha : thb) - angle0, TWO_PI);
        if (start < 0.0) start += TWO_PI;
        const double end = start + fabs(span);
        /* the span in beam angles, and its part past the full turn (the first beams) */
        const double lo[2] = {start - EPS, -INFINITY};
        const double hi[2] = {end + EPS, end - TWO_PI + EPS};
        for (int part = 0; part < (end > TWO_PI ? 2 : 1); part++) {
            for (int64_t j = lower_bound(rel, n, lo[part]); j < n && rel[j] <= hi[part]; j++) {
                const double dx = c0 * cu[j] - s0 * su[j], dy = s0 * cu[j] + c0 * su[j];
                const double r = f / (ex * dy - ey * dx);
                if (r > 0.0 && r <= max_range && r < out[j]) {
                    out[j] = r;
                    hit[j] = (int32_t)k;
                }
            }
        }
    }
}

/* 1 when the open segment p q', q' = q moved margin towards p, crosses a
   segment (strictly inside p q', anywhere on the segment), else 0. */
int sight_line_blocked(const double *seg, int64_t m, double px, double py, double qx, double qy, double margin)
{
    double dx = qx - px, dy = qy - py;
    const double len = fmax(hypot(dx, dy), 1e-12);
    dx -= dx / len * margin;
    dy -= dy / len * margin;
    const double lox = fmin(px, px + dx), hix = fmax(px, px + dx);
    const double loy = fmin(py, py + dy), hiy = fmax(py, py + dy);
    for (int64_t k = 0; k < m; k++) {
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
    return 0;
}

/* sight_line_blocked for n lines p_i q_i; p, q: rows (x, y). */
void sight_blocked(const double *seg, int64_t m, const double *p, const double *q, int64_t n, double margin,
                   uint8_t *blocked)
{
    for (int64_t i = 0; i < n; i++)
        blocked[i] = (uint8_t)sight_line_blocked(seg, m, p[2 * i], p[2 * i + 1], q[2 * i], q[2 * i + 1], margin);
}
