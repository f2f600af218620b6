#include "core/segment_emit.h"

#include <algorithm>
#include <cmath>

#include "core/integrate.h"

namespace amrstitch {
namespace {

// The ray's interval in a lattice box, clipped to the camera's [tmin, tmax]. A ray
// grazing the box at an edge leaves a zero-length chaining link and no interval.
bool box_interval(uint32_t pixel, const Ray& ray, const LatticeBox& box, SegmentSink& sink,
                  double& ta, double& tb) {
    if (!lattice_box_interval(ray, box, ta, tb)) return false;
    if (tb <= ta) {
        if (tb >= ray.tmin && ta <= ray.tmax) sink.push_in_range(pixel, ray, ta, tb, Accum{});
        return false;
    }
    ta = std::max(ta, ray.tmin);
    tb = std::min(tb, ray.tmax);
    return ta < tb;
}

// A bounding box of the cell padded so that it stays conservative: it rejects most
// rays of the screen box cheaply and the exact test alone decides.
void padded_bounds(const CellCorners& cc, Vec3& blo, Vec3& bhi) {
    blo = bhi = cc.position[0];
    for (int q = 1; q < 8; ++q) {
        for (int k = 0; k < 3; ++k) {
            blo[k] = std::min(blo[k], cc.position[q][k]);
            bhi[k] = std::max(bhi[k], cc.position[q][k]);
        }
    }
    for (int k = 0; k < 3; ++k) {
        const double pad = 1e-9 * (bhi[k] - blo[k] + std::fabs(blo[k]) + std::fabs(bhi[k]));
        blo[k] -= pad;
        bhi[k] += pad;
    }
}

// A hit clipped to the camera's [tmin, tmax], its cube parameters moved along.
CellHit clip_to_camera(const Ray& ray, const CellHit& whole) {
    CellHit hit = whole;
    const double len = whole.t1 - whole.t0;
    if (hit.t0 < ray.tmin) {
        const double f = (ray.tmin - whole.t0) / len;
        for (int q = 0; q < 3; ++q) hit.s0[q] += f * (whole.s1[q] - whole.s0[q]);
        hit.t0 = ray.tmin;
    }
    if (hit.t1 > ray.tmax) {
        const double f = (whole.t1 - ray.tmax) / len;
        for (int q = 0; q < 3; ++q) hit.s1[q] -= f * (whole.s1[q] - whole.s0[q]);
        hit.t1 = ray.tmax;
    }
    return hit;
}

}  // namespace

void SegmentEmitter::emit(size_t k, const Shading& sh, const TileRays& tile, SegmentSink& sink) {
    const PassItem& it = plan_.items[k];
    const int x0 = std::max(it.x0, tile.x0), x1 = std::min(it.x1, tile.x1);
    const int y0 = std::max(it.y0, tile.y0), y1 = std::min(it.y1, tile.y1);
    if (x0 > x1 || y0 > y1) return;
    sink.set_source(static_cast<uint32_t>(k));
    if (it.kind == kCell) {
        emit_cell(it, sh, tile, x0, y0, x1, y1, sink);
    } else {
        emit_march(it, plan_.clear[k], sh, tile, x0, y0, x1, y1, sink);
    }
}

void SegmentEmitter::emit_march(const PassItem& it, const std::vector<uint64_t>& clear,
                                const Shading& sh, const TileRays& tile, int x0, int y0, int x1,
                                int y1, SegmentSink& sink) {
    const Hierarchy& h = mesh_.hierarchy();
    LatticeBox rbox;
    RegionMarch rc;
    if (it.kind == kRegion) {
        const RegularRegion& r = mesh_.regular_regions()[it.index];
        rbox = lattice_box(h, r.level, r.cubes.lo, plus1(r.cubes.hi));
        rc = region_march(h, r);
    } else {
        const DualBlock& b = blocks_.blocks[it.index];
        rbox = lattice_box(h, b.level, b.cubes.lo, plus1(b.cubes.hi));
        rc = block_march(h, blocks_, b);
    }
    attach_transparency(rc, clear);
    // Holes that can touch this tile's part of the region.
    holes_.clear();
    for (uint32_t j = it.hole_begin; j < it.hole_end; ++j) {
        const HoleInfo& ho = plan_.holes[j];
        if (ho.x0 <= x1 && ho.x1 >= x0 && ho.y0 <= y1 && ho.y1 >= y0) holes_.push_back(&ho);
    }
    for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
            const uint32_t pix = tile.pixel(x, y);
            const Ray& ray = tile.rays[pix];
            if (TileRays::empty(ray)) continue;
            double ta, tb;
            if (!box_interval(pix, ray, rbox, sink, ta, tb)) continue;
            // The holes' t-intervals (same lattice planes as the stitch cells that fill
            // them): skipped, or (split) marched as pieces of their own.
            cuts_.clear();
            for (const HoleInfo* ho : holes_) {
                // The hole's screen bounds hold every ray that can meet it.
                if (!ho->covers(x, y)) continue;
                double ha, hb;
                if (!lattice_box_interval(ray, ho->box, ha, hb)) continue;
                ha = std::max(ha, ta);
                hb = std::min(hb, tb);
                if (ha < hb) cuts_.emplace_back(ha, hb);
            }
            std::sort(cuts_.begin(), cuts_.end());
            double cur = ta;
            size_t ci = 0;
            for (;;) {
                const double run_end = ci < cuts_.size() ? cuts_[ci].first : tb;
                march_piece(pix, ray, cur, run_end, rc, sh, 0, sink);
                if (ci >= cuts_.size()) break;
                if (it.split_holes) {
                    march_piece(pix, ray, std::max(cur, cuts_[ci].first), cuts_[ci].second, rc, sh,
                                Segment::kHolePiece, sink);
                }
                cur = std::max(cur, cuts_[ci].second);
                ++ci;
            }
        }
    }
}

void SegmentEmitter::march_piece(uint32_t pix, const Ray& ray, double a, double b,
                                 const RegionMarch& rc, const Shading& sh, uint32_t flags,
                                 SegmentSink& sink) {
    if (!(a < b && b > ray.cut0 && a < ray.cut1)) return;
    Accum acc;
    march_region(ray, a, b, rc, sh, acc, crossings_);
    sink.push_in_range(pix, ray, a, b, acc, flags);
}

void SegmentEmitter::emit_cell(const PassItem& it, const Shading& sh, const TileRays& tile, int x0,
                               int y0, int x1, int y1, SegmentSink& sink) {
    const CellCorners cc = mesh_.corners(mesh_.explicit_cells()[it.index], hints_);
    const CellGeometry geo{cc.position.data(), cc.vertex.data()};
    const CellTriangles tris = triangulate_cell(geo, exact_faces_);
    const bool transparent = sh.skip(cc.value.data());
    CellHit hits[6];
    Vec3 blo, bhi;
    padded_bounds(cc, blo, bhi);
    for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
            const uint32_t pix = tile.pixel(x, y);
            const Ray& ray = tile.rays[pix];
            if (TileRays::empty(ray)) continue;
            double ba, bb;
            if (!slab(ray, blo, bhi, ba, bb) || ba > bb) continue;
            const int n = intersect_cell(ray, geo, tris, hits);
            for (int k = 0; k < n; ++k) {
                if (hits[k].t1 <= hits[k].t0) {
                    // A grazed edge: keep it as a chaining link if in range.
                    if (hits[k].t1 < ray.tmin || hits[k].t0 > ray.tmax) continue;
                    sink.push_in_range(pix, ray, hits[k].t0, hits[k].t1, Accum{});
                    continue;
                }
                if (hits[k].t1 <= ray.tmin || hits[k].t0 >= ray.tmax) continue;
                const CellHit hit = clip_to_camera(ray, hits[k]);
                if (hit.t1 <= ray.cut0 || hit.t0 >= ray.cut1) continue;
                Accum acc;
                ++crossings_.all;
                if (!transparent) {
                    integrate_cell(ray, hit, cc.position.data(), cc.value.data(), sh, acc);
                    ++crossings_.shaded;
                }
                sink.push_in_range(pix, ray, hit.t0, hit.t1, acc);
            }
        }
    }
}

}  // namespace amrstitch
