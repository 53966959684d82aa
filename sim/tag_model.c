/* The tag model's geometry loop (sim/tag_model.py builds and loads this
   file with raycast2d.c, whose sight_line_blocked it calls): for every
   camera and tag, whether the tag could be found in the camera's image.

   A (camera c, tag k) pair passes when the tag's centre is within reach of
   the chair in the plane, the tag faces the camera within the view angle
   (normal . (t_c - centre) >= cos_max_view |t_c - centre|), all four
   corners are 0.05 m or more in front of the camera and project inside the
   image by margin pixels; with L the shortest projected edge,
   p = (1 - base_miss) / (1 + exp(-(L - edge50) / edge_scale)) >= 1e-3 and
   L >= min_edge; and no occluder segment cuts the sight lines in the plane
   from the camera to the tag's two vertical edges and its centre (ending
   sight_margin short of them: the tag's own wall).

   Camera c's optical frame in the world, for the chair at (x, y, yaw):
   R_c = Rz(yaw) M_c, t_c = Rz(yaw) m_c + (x, y, 0), with its mount (M_c,
   m_c) on the body. Pinhole projection of a world point q:
       p_cam = R_c^T (q - t_c),  u = fx x / z + cx,  v = fy y / z + cy.

   out: a row of OUT_COLS per passing pair, camera major: the pair's index
   c n + k, L, p, the corners' pixels u0 v0 .. u3 v3, the tag's centre in
   the camera frame (3) and its rotation tag -> camera R_c^T R_k (9,
   row-major); returns the number of rows. Matrices are row-major. The
   tags, cameras, occluders and parameters come as one struct (struct
   tag_scene, built once, sim/tag_model.py): ctypes converts each argument
   of every call, and the two dozen of a frame set cost more than the loop. */
#include <math.h>
#include <stdint.h>

enum { OUT_COLS = 23 };

struct seg_grid;
int sight_line_blocked(const struct seg_grid *g, double px, double py, double qx, double qy, double margin);

struct tag_scene {
    const double *corners, *centres, *normals, *rotations;
    int64_t n;
    double reach;
    const double *mount_R, *mount_t, *K, *size;
    int64_t ncam;
    double cos_max_view, margin, edge50, edge_scale, base_miss, min_edge;
    const struct seg_grid *occluders;
    double sight_margin;
};

int64_t tag_views(const struct tag_scene *s, double chair_x, double chair_y, double chair_yaw, double *out)
{
    const double *corners = s->corners, *centres = s->centres, *normals = s->normals, *rotations = s->rotations;
    const int64_t n = s->n, ncam = s->ncam;
    const double reach = s->reach, cos_max_view = s->cos_max_view, margin = s->margin, edge50 = s->edge50;
    const double edge_scale = s->edge_scale, base_miss = s->base_miss, min_edge = s->min_edge;
    const double sight_margin = s->sight_margin;
    const double *mount_R = s->mount_R, *mount_t = s->mount_t, *K = s->K, *size = s->size;
    const struct seg_grid *occluders = s->occluders;
    const double cyaw = cos(chair_yaw), syaw = sin(chair_yaw);
    int64_t rows = 0;
    for (int64_t c = 0; c < ncam; c++) {
        const double *M = mount_R + 9 * c, *m = mount_t + 3 * c;
        double R[9], t[3];
        for (int col = 0; col < 3; col++) {
            R[col] = cyaw * M[col] - syaw * M[3 + col];
            R[3 + col] = syaw * M[col] + cyaw * M[3 + col];
            R[6 + col] = M[6 + col];
        }
        t[0] = cyaw * m[0] - syaw * m[1] + chair_x;
        t[1] = syaw * m[0] + cyaw * m[1] + chair_y;
        t[2] = m[2];
        const double fx = K[4 * c], fy = K[4 * c + 1], cx = K[4 * c + 2], cy = K[4 * c + 3];
        const double w = size[2 * c], h = size[2 * c + 1];
        for (int64_t k = 0; k < n; k++) {
            double *row = out + OUT_COLS * rows;      /* the next row, kept only if the pair passes */
            double *uv = row + 3;
            const double *q0 = centres + 3 * k, *nk = normals + 3 * k, *qk = corners + 12 * k;
            const double ex = q0[0] - chair_x, ey = q0[1] - chair_y;
            if (ex * ex + ey * ey > reach * reach)
                continue;
            const double dx = t[0] - q0[0], dy = t[1] - q0[1], dz = t[2] - q0[2];
            if (nk[0] * dx + nk[1] * dy + nk[2] * dz < cos_max_view * sqrt(dx * dx + dy * dy + dz * dz))
                continue;
            int inside = 1;
            for (int j = 0; j < 4 && inside; j++) {
                const double rx = qk[3 * j] - t[0], ry = qk[3 * j + 1] - t[1], rz = qk[3 * j + 2] - t[2];
                /* R^T r: the columns of R (the optical axes in the world) dotted with r */
                const double xc = R[0] * rx + R[3] * ry + R[6] * rz;
                const double yc = R[1] * rx + R[4] * ry + R[7] * rz;
                const double zc = R[2] * rx + R[5] * ry + R[8] * rz;
                if (!(zc > 0.05)) {
                    inside = 0;
                    break;
                }
                uv[2 * j] = fx * xc / zc + cx;
                uv[2 * j + 1] = fy * yc / zc + cy;
                inside = uv[2 * j] >= margin && uv[2 * j] <= w - margin
                         && uv[2 * j + 1] >= margin && uv[2 * j + 1] <= h - margin;
            }
            if (!inside)
                continue;
            double L = INFINITY;
            for (int j = 0; j < 4; j++) {
                const int j1 = (j + 1) % 4;
                const double l = hypot(uv[2 * j1] - uv[2 * j], uv[2 * j1 + 1] - uv[2 * j + 1]);
                L = l < L ? l : L;
            }
            const double p = (1.0 - base_miss) / (1.0 + exp(-(L - edge50) / edge_scale));
            if (!(p >= 1e-3 && L >= min_edge))
                continue;
            if (sight_line_blocked(occluders, t[0], t[1], qk[0], qk[1], sight_margin)
                || sight_line_blocked(occluders, t[0], t[1], qk[3], qk[4], sight_margin)
                || sight_line_blocked(occluders, t[0], t[1], q0[0], q0[1], sight_margin))
                continue;
            row[0] = (double)(c * n + k);
            rows++;
            row[1] = L;
            row[2] = p;
            double *tc = row + 11, *Rc = row + 14;
            for (int i = 0; i < 3; i++) {
                tc[i] = R[i] * -dx + R[3 + i] * -dy + R[6 + i] * -dz;          /* R^T (centre - t) */
                for (int j = 0; j < 3; j++) {
                    const double *Rk = rotations + 9 * k;
                    Rc[3 * i + j] = R[i] * Rk[j] + R[3 + i] * Rk[3 + j] + R[6 + i] * Rk[6 + j];
                }
            }
        }
    }
    return rows;
}
