#include "core/integrate.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {
namespace {

// integrate_cell with pre-integrated pieces: values at the piece ends, the crossing's
// own ends at the hit's cube parameters.
void integrate_cell_pieces(const Ray& r, const CellHit& hit, const Vec3* position,
                           const double* value, const Shading& sh, Accum& acc) {
    const int n = sh.samples;
    auto table_position = [&](const Vec3& s) {
        return sh.pre->position(*sh.tf, trilinear(value, s[0], s[1], s[2]));
    };
    const Vec3 e0{clamp_unit(hit.s0[0]), clamp_unit(hit.s0[1]), clamp_unit(hit.s0[2])};
    const Vec3 e1{clamp_unit(hit.s1[0]), clamp_unit(hit.s1[1]), clamp_unit(hit.s1[2])};
    auto end_position = [&](int i, double t) {
        if (i == 0) return table_position(e0);
        if (i == n) return table_position(e1);
        const double f = static_cast<double>(i) / n;
        Vec3 s{e0[0] + f * (e1[0] - e0[0]), e0[1] + f * (e1[1] - e0[1]),
               e0[2] + f * (e1[2] - e0[2])};
        if (sh.mapping == Mapping::Exact) {
            const Vec3 x{r.o[0] + t * r.d[0], r.o[1] + t * r.d[1], r.o[2] + t * r.d[2]};
            s = invert_cell_map(position, x, s);
        }
        return table_position(s);
    };
    integrate_pieces(r, hit.t0, hit.t1, (hit.t1 - hit.t0) / n, sh, end_position, acc);
}

}  // namespace

Vec3 invert_cell_map(const Vec3* p, const Vec3& x, Vec3 s) {
    for (int it = 0; it < 12; ++it) {
        const double u = s[0], v = s[1], w = s[2];
        const double wu[2] = {1 - u, u}, wv[2] = {1 - v, v}, ww[2] = {1 - w, w};
        const double du[2] = {-1, 1};
        Vec3 f{0, 0, 0};
        double J[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        for (int c = 0; c < 8; ++c) {
            const int i = c & 1, j = (c >> 1) & 1, k = (c >> 2) & 1;
            const double b = wu[i] * wv[j] * ww[k];
            const double bu = du[i] * wv[j] * ww[k];
            const double bv = wu[i] * du[j] * ww[k];
            const double bw = wu[i] * wv[j] * du[k];
            for (int a = 0; a < 3; ++a) {
                f[a] += b * p[c][a];
                J[a][0] += bu * p[c][a];
                J[a][1] += bv * p[c][a];
                J[a][2] += bw * p[c][a];
            }
        }
        const double rx = x[0] - f[0], ry = x[1] - f[1], rz = x[2] - f[2];
        // Cramer's rule; a singular Jacobian (collapsed corner) ends the iteration.
        const double c00 = J[1][1] * J[2][2] - J[1][2] * J[2][1];
        const double c01 = J[1][2] * J[2][0] - J[1][0] * J[2][2];
        const double c02 = J[1][0] * J[2][1] - J[1][1] * J[2][0];
        const double det = J[0][0] * c00 + J[0][1] * c01 + J[0][2] * c02;
        if (!(std::fabs(det) > 0) || !std::isfinite(det)) break;
        const double inv = 1.0 / det;
        const double d0 = (rx * c00 + ry * (J[0][2] * J[2][1] - J[0][1] * J[2][2]) +
                           rz * (J[0][1] * J[1][2] - J[0][2] * J[1][1])) *
                          inv;
        const double d1 = (rx * c01 + ry * (J[0][0] * J[2][2] - J[0][2] * J[2][0]) +
                           rz * (J[0][2] * J[1][0] - J[0][0] * J[1][2])) *
                          inv;
        const double d2 = (rx * c02 + ry * (J[0][1] * J[2][0] - J[0][0] * J[2][1]) +
                           rz * (J[0][0] * J[1][1] - J[0][1] * J[1][0])) *
                          inv;
        s = {clamp_unit(u + d0), clamp_unit(v + d1), clamp_unit(w + d2)};
        if (std::fabs(d0) + std::fabs(d1) + std::fabs(d2) < 1e-13) break;
    }
    // Also false for NaN (clamp_unit passes NaN through): a NaN position or guess.
    AMRSTITCH_DCHECK(s[0] >= 0 && s[0] <= 1 && s[1] >= 0 && s[1] <= 1 && s[2] >= 0 && s[2] <= 1);
    return s;
}

void integrate_cell(const Ray& r, const CellHit& hit, const Vec3* position, const double* value,
                    const Shading& sh, Accum& acc) {
    const int n = sh.samples;
    AMRSTITCH_DCHECK(n >= 1);
    const double ds = (hit.t1 - hit.t0) / n;
    if (!(ds > 0)) return;
    if (sh.pre) return integrate_cell_pieces(r, hit, position, value, sh, acc);
    const bool cut = crosses_range(r, hit.t0, hit.t1);
    double c[4];
    for (int i = 0; i < n; ++i) {
        double len = ds;
        if (cut && !((len = slab_in_range(r, hit.t0, hit.t1, ds, i, n)) > 0)) continue;
        const double f = (i + 0.5) / n;
        Vec3 s{hit.s0[0] + f * (hit.s1[0] - hit.s0[0]), hit.s0[1] + f * (hit.s1[1] - hit.s0[1]),
               hit.s0[2] + f * (hit.s1[2] - hit.s0[2])};
        if (sh.mapping == Mapping::Exact) {
            const double t = hit.t0 + (i + 0.5) * ds;
            const Vec3 x{r.o[0] + t * r.d[0], r.o[1] + t * r.d[1], r.o[2] + t * r.d[2]};
            s = invert_cell_map(position, x, s);
        } else {
            for (double& q : s) q = clamp_unit(q);
        }
        sh.shade(trilinear(value, s[0], s[1], s[2]), c);
        acc.sample(c, len * sh.inv_unit);
    }
}

}  // namespace amrstitch
