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

// Every segment is an edge t0 -> t1 between t values; they chain iff every t value is
// entered as often as it is left, except the first start and the last end. This accepts
// links of zero or inverted length at grazed edges (their t values come bit-identical
// from the neighbours) in any order. An unbalanced pair "end, then start" is a gap, a
// crack only when it lies inside the dual box that the pass must tile; any other
// imbalance is an overlap.
bool ChainCheck::chained(const Segment* b, const Segment* e, const Ray& ray, int level) {
    if (e - b < 2) return true;
    // The common case: no links, and sorted segments meet end to start exactly.
    bool links = b->flags != 0;
    bool meet = true;
    for (const Segment* s = b + 1; s < e; ++s) {
        links |= s->flags != 0;
        meet &= s[-1].t1 == s->t0;
    }
    if (meet && !links) return true;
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
            const double tm = 0.5 * (prev_t + t);
            const Vec3 p{ray.o[0] + tm * ray.d[0], ray.o[1] + tm * ray.d[1],
                         ray.o[2] + tm * ray.d[2]};
            if (inside_dual(*h_, level, p)) return false;
        }
        seen = true;
        prev = bal;
        prev_t = t;
    }
    return !seen || prev == 1;
}

}  // namespace amrstitch
