#include "core/index_box.h"

#include <algorithm>
#include <sstream>

namespace amrstitch {

IndexBox IndexBox::intersection(const IndexBox& o) const {
    IndexBox r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = std::max(lo[a], o.lo[a]);
        r.hi[a] = std::min(hi[a], o.hi[a]);
    }
    return r;
}

IndexBox IndexBox::grown(int64_t n) const {
    IndexBox r = *this;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] -= n;
        r.hi[a] += n;
    }
    return r;
}

IndexBox IndexBox::coarsened(int64_t ratio) const {
    IndexBox r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = floor_div(lo[a], ratio);
        r.hi[a] = floor_div(hi[a], ratio);
    }
    return r;
}

IndexBox IndexBox::refined(int64_t ratio) const {
    IndexBox r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = lo[a] * ratio;
        r.hi[a] = (hi[a] + 1) * ratio - 1;
    }
    return r;
}

bool IndexBox::aligned_to(int64_t ratio) const {
    for (int a = 0; a < 3; ++a) {
        if (lo[a] - floor_div(lo[a], ratio) * ratio != 0) return false;
        if ((hi[a] + 1) - floor_div(hi[a] + 1, ratio) * ratio != 0) return false;
    }
    return true;
}

void subtract(const IndexBox& a, const IndexBox& b, std::vector<IndexBox>& out) {
    if (a.intersection(b).empty()) {
        if (!a.empty()) out.push_back(a);
        return;
    }
    IndexBox rest = a;
    // Peel off the slabs of `rest` below and above b, one axis at a time.
    for (int axis = 0; axis < 3; ++axis) {
        if (rest.lo[axis] < b.lo[axis]) {
            IndexBox below = rest;
            below.hi[axis] = b.lo[axis] - 1;
            out.push_back(below);
            rest.lo[axis] = b.lo[axis];
        }
        if (rest.hi[axis] > b.hi[axis]) {
            IndexBox above = rest;
            above.lo[axis] = b.hi[axis] + 1;
            out.push_back(above);
            rest.hi[axis] = b.hi[axis];
        }
    }
}

std::string to_string(const IndexBox& box) {
    std::ostringstream s;
    s << "(" << box.lo[0] << "," << box.lo[1] << "," << box.lo[2] << ")-(" << box.hi[0] << ","
      << box.hi[1] << "," << box.hi[2] << ")";
    return s.str();
}

}  // namespace amrstitch
