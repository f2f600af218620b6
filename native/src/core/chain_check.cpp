#include "core/chain_check.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {

namespace {

Vec3 at(const Ray& ray, double t) {
    return {ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1], ray.o[2] + t * ray.d[2]};
}

bool gap_is_crack(const Ray& ray, double t0, double t1, const PassMesh& pass) {
    return pass.mesh->holds(at(ray, 0.5 * (t0 + t1)), pass.min_level);
}

// A chain may end at the ray's own limits (near and far plane, depth, clip range); any
// other end must be the mesh's outer boundary, so the point `step` past it (away from
// the chain) lies outside the mesh. Frame units are finest cells: a step of 1e-6 of one
// is far above the rounding of t and far below any cell.
bool end_is_crack(const Ray& ray, double t, double step, const PassMesh& pass) {
    const double lo = std::max(ray.tmin, ray.cut0), hi = std::min(ray.tmax, ray.cut1);
    const double slack = 1e-9 * (1.0 + std::fabs(t));
    if (t <= lo + slack || t >= hi - slack) return false;
    return pass.mesh->holds(at(ray, t + step), pass.min_level);
}

constexpr double kStep = 1e-6;

}  // namespace

// Every segment is an edge t0 -> t1 between t values; they chain iff every t value is
// entered as often as it is left, except the first start and the last end. This accepts
// links of zero or inverted length at grazed edges (their t values come bit-identical
// from the neighbours) in any order. An unbalanced pair "end, then start" is a gap, a
// crack where the pass must tile (gap_is_crack); any other imbalance is an overlap.
bool ChainCheck::chained(const Segment* b, const Segment* e, const Ray& ray, const PassMesh& pass) {
    if (e == b) return true;
    // The common case: no links, and sorted segments meet end to start exactly.
    bool links = b->inverted();
    bool meet = true;
    for (const Segment* s = b + 1; s < e; ++s) {
        links |= s->inverted();
        meet &= s[-1].t1 == s->t0;
    }
    if (meet && !links) {
        return !end_is_crack(ray, b->t0, -kStep, pass) && !end_is_crack(ray, e[-1].t1, kStep, pass);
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
            if (!s->inverted()) real[find(id(s->t0))] = 1;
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
            if (gap_is_crack(ray, prev_t, t, pass)) return false;
        }
        if (!seen && end_is_crack(ray, t, -kStep, pass)) return false;
        seen = true;
        prev = bal;
        prev_t = t;
    }
    if (!seen) return true;
    if (prev != 1) return false;
    return !end_is_crack(ray, prev_t, kStep, pass);
}

}  // namespace amrstitch
