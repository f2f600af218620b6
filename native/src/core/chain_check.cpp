#include "core/chain_check.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {

bool inside_dual(const Hierarchy& h, int level, const Vec3& p) {
    const Vec3& dx = h.level(level).dx;
    Index3 i;
    for (int a = 0; a < 3; ++a) {
        // Frame 0 is the low corner of index frame_lo (hierarchy.h): p / dx stays small
        // and exact however large the domain's indices; frame_lo is added as an integer.
        const double q = p[a] / dx[a] - 0.5;
        if (!(std::fabs(q) < 1e18)) return false;
        i[a] = h.level(level).frame_lo[a] + static_cast<int64_t>(std::floor(q));
    }
    for (int c = 0; c < 8; ++c) {
        const Index3 j{i[0] + (c & 1), i[1] + ((c >> 1) & 1), i[2] + ((c >> 2) & 1)};
        if (!h.find(level, j).valid()) return false;
    }
    return true;
}

namespace {
Vec3 at(const Ray& ray, double t) {
    return {ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1], ray.o[2] + t * ray.d[2]};
}
}  // namespace

bool ChainCheck::gap_is_crack(const Ray& ray, double t0, double t1, int level,
                              bool complete) const {
    const Vec3 p = at(ray, 0.5 * (t0 + t1));
    return complete ? mesh_->holds(p) : inside_dual(*h_, level, p);
}

// A chain may end at the ray's own limits (near and far plane, depth, clip range); any
// other end must be the mesh's outer boundary, so the point `step` past it (in the
// direction away from the chain) lies outside the mesh.
bool ChainCheck::end_is_crack(const Ray& ray, double t, double step) const {
    const double lo = std::max(ray.tmin, ray.cut0), hi = std::min(ray.tmax, ray.cut1);
    // Frame units are finest cells: 1e-6 of one is far above rounding of t, far below
    // any cell.
    const double slack = 1e-9 * (1.0 + std::fabs(t));
    if (t <= lo + slack || t >= hi - slack) return false;
    return mesh_->holds(at(ray, t + step));
}

// Every segment is an edge t0 -> t1 between t values; they chain iff every t value is
// entered as often as it is left, except the first start and the last end. This accepts
// links of zero or inverted length at grazed edges (their t values come bit-identical
// from the neighbours) in any order. An unbalanced pair "end, then start" is a gap, a
// crack where the pass must tile (gap_is_crack); any other imbalance is an overlap.
bool ChainCheck::chained(const Segment* b, const Segment* e, const Ray& ray, int level,
                         bool complete) {
    constexpr double kStep = 1e-6;
    if (e == b) return true;
    // The common case: no links, and sorted segments meet end to start exactly.
    bool links = b->flags != 0;
    bool meet = true;
    for (const Segment* s = b + 1; s < e; ++s) {
        links |= s->flags != 0;
        meet &= s[-1].t1 == s->t0;
    }
    if (meet && !links) {
        return !complete ||
               (!end_is_crack(ray, b->t0, -kStep) && !end_is_crack(ray, e[-1].t1, kStep));
    }
    auto& nodes = nodes_;
    nodes.clear();
    if (links) {
        // A ray that only grazes cells (at an edge, next to empty space) leaves a
        // component of links that touches no proper segment: it carries nothing and is
        // dropped before the check. Components via union-find over the t values.
        auto& ts = tvals_;
        ts.clear();
        for (const Segment* s = b; s < e; ++s) {
            ts.push_back(s->t0);
            ts.push_back(s->t1);
        }
        std::sort(ts.begin(), ts.end());
        ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
        auto& parent = parent_;
        parent.resize(ts.size());
        for (size_t k = 0; k < ts.size(); ++k) parent[k] = k;
        auto find = [&](size_t x) {
            while (parent[x] != x) x = parent[x] = parent[parent[x]];
            return x;
        };
        auto id = [&](double t) {
            return static_cast<size_t>(std::lower_bound(ts.begin(), ts.end(), t) - ts.begin());
        };
        for (const Segment* s = b; s < e; ++s) parent[find(id(s->t0))] = find(id(s->t1));
        auto& real = real_;
        real.assign(ts.size(), 0);
        for (const Segment* s = b; s < e; ++s) {
            if (s->flags == 0) real[find(id(s->t0))] = 1;
        }
        for (const Segment* s = b; s < e; ++s) {
            if (!real[find(id(s->t0))]) continue;
            nodes.emplace_back(s->t0, -1);
            nodes.emplace_back(s->t1, +1);
        }
    } else {
        for (const Segment* s = b; s < e; ++s) {
            nodes.emplace_back(s->t0, -1);
            nodes.emplace_back(s->t1, +1);
        }
    }
    std::sort(nodes.begin(), nodes.end());
    int prev = 0;  // balance of the previous unbalanced node
    double prev_t = 0.0;
    bool seen = false;
    for (size_t k = 0; k < nodes.size();) {
        const double t = nodes[k].first;
        int bal = 0;
        while (k < nodes.size() && nodes[k].first == t) bal += nodes[k++].second;
        if (bal == 0) continue;
        if (bal < -1 || bal > 1) return false;
        if (!seen) {
            if (bal != -1) return false;  // an end before any start
        } else if (bal == prev) {
            return false;  // two starts or two ends in a row: overlap
        } else if (bal == -1) {
            // prev was an end at prev_t: a gap up to t.
            if (gap_is_crack(ray, prev_t, t, level, complete)) return false;
        }
        if (!seen && complete && end_is_crack(ray, t, -kStep)) return false;
        seen = true;
        prev = bal;
        prev_t = t;
    }
    if (!seen) return true;
    if (prev != 1) return false;
    return !complete || !end_is_crack(ray, prev_t, kStep);
}

}  // namespace amrstitch
