#include "core/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "core/dual_blocks.h"
#include "core/region_march.h"
#include "core/thread_pool.h"

namespace amrstitch {

namespace {

// kBlock: a dual block (dual_blocks.h), marched like a region without holes. Every
// DualHex explicit cell belongs to a block, so kCell items are the stitch cells.
enum ItemKind : uint8_t { kRegion = 0, kCell = 1, kBlock = 2 };

struct HoleInfo {
    LatticeBox box;
    int x0, y0, x1, y1;
};

Index3 plus1(const Index3& i) { return {i[0] + 1, i[1] + 1, i[2] + 1}; }

void box_corners(const Vec3& lo, const Vec3& hi, Vec3* out) {
    for (int c = 0; c < 8; ++c) {
        out[c] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]};
    }
}

}  // namespace

struct Renderer::Item {
    uint32_t index = 0;
    uint8_t kind = kRegion;
    bool skip_holes = false;
    bool culled = false;  // transparent, not projected (x1 < x0 too)
    int16_t level = 0;
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    uint32_t hole_begin = 0, hole_end = 0;
};

struct Renderer::TileScratch {
    std::vector<Ray> rays;
    std::vector<Segment> segs;
    std::vector<Segment> sorted;             // the counting sort's target
    std::vector<uint32_t> first_of, cursor;  // per pixel of the tile
    std::vector<std::pair<double, double>> cuts;
    std::vector<const HoleInfo*> holes;
    std::vector<std::pair<double, int>> nodes;
    std::vector<double> tvals;
    std::vector<size_t> parent;
    std::vector<char> real;
    size_t max_segs = 0;
    const std::vector<HoleInfo>* hole_table = nullptr;
    const std::vector<std::vector<uint64_t>>* clear_table = nullptr;  // per item
};

Renderer::Renderer(const Mesh& mesh, const Camera& camera, const TransferFunction& tf,
                   RenderSettings settings)
    : mesh_(mesh),
      blocks_(mesh.dual_blocks()),
      camera_(camera_in_mesh_frame(camera, mesh.hierarchy(), mesh.max_level())),  // issue 12
      tf_(tf),
      settings_(std::move(settings)) {
    if (settings_.samples_per_cell < 1 || settings_.samples_per_cell > kMaxSamplesPerCell) {
        throw std::invalid_argument("render: samples_per_cell must be in 1.." +
                                    std::to_string(kMaxSamplesPerCell));
    }
    for (double b : settings_.background) {
        if (!std::isfinite(b) || std::fabs(b) > kMaxColour) {
            throw std::invalid_argument("render: background values must be finite, |b| <= 1e38");
        }
    }
    if (settings_.threads < 0 || settings_.threads > kMaxThreads) {
        throw std::invalid_argument("render: threads must be in 0.." + std::to_string(kMaxThreads) +
                                    " (0: every core)");
    }
    if (settings_.tile_size < 4 || settings_.tile_size > 1024) {
        throw std::invalid_argument("render: tile_size must be in 4..1024");
    }
    for (const LevelStyle& s : settings_.levels) {
        if (!(s.opacity >= 0) || !std::isfinite(s.opacity) || !(s.saturation >= 0) ||
            !std::isfinite(s.saturation)) {
            throw std::invalid_argument("render: level weights must be finite and >= 0");
        }
    }
    // The finest level present in the mesh (a mesh may be built for fewer levels).
    finest_ = 0;
    for (const auto& r : mesh_.regular_regions()) finest_ = std::max(finest_, r.level);
    for (const auto& c : mesh_.explicit_cells()) finest_ = std::max(finest_, int(c.level));
}

Shading Renderer::shading_for(int level) const {
    Shading sh;
    sh.tf = &tf_;
    sh.samples = settings_.samples_per_cell;
    sh.mapping = settings_.mapping;
    sh.inv_unit = mesh_.hierarchy().frame_scale() / tf_.unit();  // ds is in frame units
    const size_t l = static_cast<size_t>(level);
    sh.style = l < settings_.levels.size() ? settings_.levels[l] : LevelStyle{};
    sh.plain_style = sh.style.opacity == 1.0 && sh.style.saturation == 1.0;
    return sh;
}

std::vector<int> Renderer::pass_levels(int pass) const {
    if (pass < 0 || pass > finest_) throw std::out_of_range("render: pass out of range");
    std::vector<int> out;
    if (settings_.order == PassOrder::TopDown) {
        for (int l = 0; l <= pass; ++l) out.push_back(l);
    } else {
        for (int l = finest_ - pass; l <= finest_; ++l) out.push_back(l);
    }
    return out;
}

bool Renderer::inside_dual(int level, const Vec3& p) const {
    // Inside some lattice cube of `level` whose 8 corners are cells of that level.
    const Hierarchy& h = mesh_.hierarchy();
    const Vec3& dx = h.level(level).dx;
    Index3 i;
    for (int a = 0; a < 3; ++a) {
        const double q = (p[a] - h.origin()[a]) / dx[a] - 0.5;
        if (!std::isfinite(q)) return false;
        i[a] = static_cast<int64_t>(std::floor(q));
    }
    for (int c = 0; c < 8; ++c) {
        const Index3 j{i[0] + (c & 1), i[1] + ((c >> 1) & 1), i[2] + ((c >> 2) & 1)};
        if (!h.find(level, j).valid()) return false;
    }
    return true;
}

PassResult Renderer::render_pass(int pass, RenderControl* control) const {
    const auto start = std::chrono::steady_clock::now();
    PassResult result;
    result.levels = pass_levels(pass);
    const Hierarchy& h = mesh_.hierarchy();
    const int W = camera_.width(), H = camera_.height();
    const bool top_down = settings_.order == PassOrder::TopDown;
    const int coarsest = top_down ? 0 : finest_ - pass;
    const int finest_in_pass = top_down ? pass : finest_;

    // 1. Select the pass's cells.
    std::vector<Item> items;
    const auto& regions = mesh_.regular_regions();
    const auto& cells = mesh_.explicit_cells();
    for (size_t i = 0; i < regions.size(); ++i) {
        const RegularRegion& r = regions[i];
        if (r.level < coarsest || r.level > finest_in_pass || r.cubes.empty()) continue;
        Item it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kRegion;
        it.level = static_cast<int16_t>(r.level);
        it.skip_holes = r.level < finest_in_pass && !r.holes.empty();
        items.push_back(it);
    }
    auto in_pass = [&](int level, int32_t removed_at) {
        return top_down ? (level <= pass && pass < removed_at)
                        : (level >= coarsest && removed_at > finest_);
    };
    for (size_t i = 0; i < blocks_.blocks.size(); ++i) {
        const DualBlock& b = blocks_.blocks[i];
        if (!in_pass(b.level, b.removed_at)) continue;
        Item it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kBlock;
        it.level = static_cast<int16_t>(b.level);
        items.push_back(it);
    }
    for (size_t i = 0; i < cells.size(); ++i) {
        const ExplicitCell& c = cells[i];
        if (blocks_.block_of_cell[i] != DualBlocks::kNone) continue;  // marched in its block
        if (!in_pass(c.level, c.removed_at)) continue;
        Item it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kCell;
        it.level = c.level;
        items.push_back(it);
    }
    // Hole slots, so the parallel bounds step can write them in place.
    std::vector<HoleInfo> holes;
    {
        size_t n = 0;
        for (Item& it : items) {
            if (it.kind != kRegion || !it.skip_holes) continue;
            it.hole_begin = static_cast<uint32_t>(n);
            n += regions[it.index].holes.size();
            it.hole_end = static_cast<uint32_t>(n);
        }
        holes.resize(n);
    }

    // 2. Screen bounds, and the transparent cubes of each region (parallel over chunks
    // of items).
    std::vector<std::vector<uint64_t>> clear(items.size());
    const size_t chunk = 4096;
    const size_t nchunks = (items.size() + chunk - 1) / chunk;
    parallel_for(nchunks, settings_.threads, [&](size_t ci, int) {
        Vec3 pts[8];
        const size_t end = std::min(items.size(), (ci + 1) * chunk);
        for (size_t k = ci * chunk; k < end; ++k) {
            Item& it = items[k];
            auto off_screen = [&it]() {
                it.x0 = it.y0 = 0;
                it.x1 = it.y1 = -1;
            };
            if (it.kind == kRegion || it.kind == kBlock) {
                const bool region = it.kind == kRegion;
                const RegularRegion* r = region ? &regions[it.index] : nullptr;
                const DualBlock* blk = region ? nullptr : &blocks_.blocks[it.index];
                const IndexBox& cubes = region ? r->cubes : blk->cubes;
                box_corners(h.cell_centre(it.level, cubes.lo),
                            h.cell_centre(it.level, plus1(cubes.hi)), pts);
                if (!camera_.pixel_bounds(pts, 8, it.x0, it.y0, it.x1, it.y1)) {
                    off_screen();
                    continue;
                }
                // Transparency only for what is on screen: the bits cost a pass over cubes.
                transparent_cubes(region ? region_march(h, *r) : block_march(h, blocks_, *blk),
                                  shading_for(it.level), clear[k]);
                if (!settings_.check_watertight && all_set(clear[k], cubes.num_cells())) {
                    it.culled = true;
                    off_screen();
                    continue;
                }
                for (uint32_t j = it.hole_begin; j < it.hole_end; ++j) {
                    const IndexBox& hb = r->holes[j - it.hole_begin];
                    HoleInfo& hi = holes[j];
                    hi.box = lattice_box(h, it.level, hb.lo, plus1(hb.hi));
                    Vec3 hp[8];
                    box_corners(hi.box.wlo, hi.box.whi, hp);
                    if (!camera_.pixel_bounds(hp, 8, hi.x0, hi.y0, hi.x1, hi.y1)) {
                        hi.x0 = hi.y0 = 0;
                        hi.x1 = hi.y1 = -1;
                    }
                }
            } else {
                const CellCorners cc = mesh_.corners(cells[it.index]);
                if (!settings_.check_watertight && shading_for(it.level).skip(cc.value.data())) {
                    it.culled = true;
                    continue;
                }
                for (int c = 0; c < 8; ++c) pts[c] = cc.position[c];
                if (!camera_.pixel_bounds(pts, 8, it.x0, it.y0, it.x1, it.y1)) off_screen();
            }
        }
    });

    // 3. Bin into tiles (CSR).
    // Cells an item stands for in this pass (a region's holes belong to finer cells).
    auto item_cubes = [&](const Item& it) -> uint64_t {
        if (it.kind == kBlock) {
            return static_cast<uint64_t>(blocks_.blocks[it.index].cubes.num_cells());
        }
        if (it.kind != kRegion) return 1;
        const RegularRegion& r = regions[it.index];
        uint64_t n = static_cast<uint64_t>(r.cubes.num_cells());
        if (it.skip_holes) {
            for (const IndexBox& hb : r.holes) n -= static_cast<uint64_t>(hb.num_cells());
        }
        return n;
    };
    const int ts = settings_.tile_size;
    const int ntx = (W + ts - 1) / ts, nty = (H + ts - 1) / ts;
    const size_t ntiles = static_cast<size_t>(ntx) * nty;
    std::vector<uint64_t> start_of(ntiles + 1, 0);
    PassStats& st = result.stats;
    for (const Item& it : items) {
        if (it.culled) {
            st.culled_cells += item_cubes(it);
            continue;
        }
        if (it.x0 > it.x1) continue;
        const uint64_t n = item_cubes(it);
        st.cells_projected += n;
        if (it.kind == kRegion) {
            ++st.regions;
        } else {
            st.explicit_cells += n;
            if (it.kind == kBlock) ++st.dual_blocks;
        }
        for (int ty = it.y0 / ts; ty <= it.y1 / ts; ++ty) {
            for (int tx = it.x0 / ts; tx <= it.x1 / ts; ++tx) ++start_of[ty * ntx + tx + 1];
        }
    }
    for (size_t t = 0; t < ntiles; ++t) start_of[t + 1] += start_of[t];
    std::vector<uint32_t> bins(start_of[ntiles]);
    {
        std::vector<uint64_t> fill(start_of.begin(), start_of.end() - 1);
        for (size_t k = 0; k < items.size(); ++k) {
            const Item& it = items[k];
            if (it.x0 > it.x1) continue;
            for (int ty = it.y0 / ts; ty <= it.y1 / ts; ++ty) {
                for (int tx = it.x0 / ts; tx <= it.x1 / ts; ++tx) {
                    bins[fill[ty * ntx + tx]++] = static_cast<uint32_t>(k);
                }
            }
        }
    }
    st.bin_bytes = bins.size() * sizeof(uint32_t) + start_of.size() * sizeof(uint64_t);

    // 4. Tiles in parallel.
    result.image.assign(static_cast<size_t>(W) * H * 4, 0.0f);
    const int nthreads = resolve_threads(settings_.threads);
    std::vector<TileScratch> scratch(static_cast<size_t>(nthreads));
    std::vector<PassStats> wstats(static_cast<size_t>(nthreads));
    for (auto& s : scratch) {
        s.hole_table = &holes;
        s.clear_table = &clear;
    }
    std::atomic<size_t> done{0};
    if (control) control->progress = 0.0;
    auto stop = [control]() { return control && control->cancel.load(); };
    parallel_for(
        ntiles, nthreads,
        [&](size_t t, int w) {
            const size_t b = start_of[t], e = start_of[t + 1];
            render_tile(items, bins.data() + b, e - b, static_cast<int>(t % ntx),
                        static_cast<int>(t / ntx), pass, scratch[w], result.image.data(), wstats[w],
                        &result.debug_segments);
            const size_t d = ++done;
            if (control) control->progress = static_cast<double>(d) / ntiles;
        },
        stop);
    for (size_t w = 0; w < wstats.size(); ++w) {
        st.unchained_pixels += wstats[w].unchained_pixels;
        st.segments += wstats[w].segments;
        st.cell_crossings += wstats[w].cell_crossings;
        st.shaded_crossings += wstats[w].shaded_crossings;
        // Two buffers per thread: the segments and their bucketed copy.
        st.peak_segment_bytes += 2 * scratch[w].max_segs * sizeof(Segment);
    }
    const double scale = mesh_.hierarchy().frame_scale();  // debug t back to world distance
    for (Segment& sg : result.debug_segments) {
        sg.t0 *= scale;
        sg.t1 *= scale;
    }
    st.watertight_checked = settings_.check_watertight;
    result.complete = done.load() == ntiles;
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

// Do the segments [b, e) of one pixel chain into one piece? Every segment is an edge
// t0 -> t1 between t values; they chain iff every t value is entered as often as it is
// left, except the first start and the last end. This accepts links of zero or inverted
// length at grazed edges (their t values come bit-identical from the neighbours) in any
// order. An unbalanced pair "end, then start" is a gap, a crack only when it lies inside
// the dual box that the pass must tile; any other imbalance is an overlap.
bool Renderer::chained(TileScratch& sc, size_t b, size_t e, const Ray& ray, int level) const {
    // The common case: no links, and sorted segments meet end to start exactly.
    bool links = sc.segs[b].flags != 0;
    bool meet = true;
    for (size_t k = b + 1; k < e; ++k) {
        links |= sc.segs[k].flags != 0;
        meet &= sc.segs[k - 1].t1 == sc.segs[k].t0;
    }
    if (meet && !links) return true;
    auto& nodes = sc.nodes;
    nodes.clear();
    if (links) {
        // A ray that only grazes cells (at an edge, next to empty space) leaves a
        // component of links that touches no proper segment: it carries nothing and is
        // dropped before the check. Components via union-find over the t values.
        auto& ts = sc.tvals;
        ts.clear();
        for (size_t k = b; k < e; ++k) {
            ts.push_back(sc.segs[k].t0);
            ts.push_back(sc.segs[k].t1);
        }
        std::sort(ts.begin(), ts.end());
        ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
        auto& parent = sc.parent;
        parent.resize(ts.size());
        for (size_t k = 0; k < ts.size(); ++k) parent[k] = k;
        auto find = [&](size_t x) {
            while (parent[x] != x) x = parent[x] = parent[parent[x]];
            return x;
        };
        auto id = [&](double t) {
            return static_cast<size_t>(std::lower_bound(ts.begin(), ts.end(), t) - ts.begin());
        };
        for (size_t k = b; k < e; ++k) {
            parent[find(id(sc.segs[k].t0))] = find(id(sc.segs[k].t1));
        }
        auto& real = sc.real;
        real.assign(ts.size(), 0);
        for (size_t k = b; k < e; ++k) {
            if (sc.segs[k].flags == 0) real[find(id(sc.segs[k].t0))] = 1;
        }
        for (size_t k = b; k < e; ++k) {
            if (!real[find(id(sc.segs[k].t0))]) continue;
            nodes.emplace_back(sc.segs[k].t0, -1);
            nodes.emplace_back(sc.segs[k].t1, +1);
        }
    } else {
        for (size_t k = b; k < e; ++k) {
            nodes.emplace_back(sc.segs[k].t0, -1);
            nodes.emplace_back(sc.segs[k].t1, +1);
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
            if (inside_dual(level, p)) return false;
        }
        seen = true;
        prev = bal;
        prev_t = t;
    }
    return !seen || prev == 1;
}

void Renderer::render_tile(const std::vector<Item>& items, const uint32_t* bin, size_t bin_size,
                           int tile_x, int tile_y, int pass, TileScratch& sc, float* image,
                           PassStats& stats, std::vector<Segment>* debug) const {
    // A complete pass must cover the level-0 dual box; a partial bottom-up pass (levels
    // c..L) must cover the dual of its coarsest level c.
    const int check_level = settings_.order == PassOrder::TopDown ? 0 : finest_ - pass;
    const Hierarchy& h = mesh_.hierarchy();
    const int W = camera_.width(), H = camera_.height();
    const int ts = settings_.tile_size;
    const int px0 = tile_x * ts, py0 = tile_y * ts;
    const int px1 = std::min(W, px0 + ts) - 1, py1 = std::min(H, py0 + ts) - 1;
    const int tw = px1 - px0 + 1;
    sc.rays.resize(static_cast<size_t>(ts) * ts);
    for (int y = py0; y <= py1; ++y) {
        for (int x = px0; x <= px1; ++x) sc.rays[(y - py0) * tw + (x - px0)] = camera_.ray(x, y);
    }
    sc.segs.clear();
    const auto& regions = mesh_.regular_regions();
    const auto& cells = mesh_.explicit_cells();
    const std::vector<HoleInfo>& hole_table = *sc.hole_table;

    Shading shading;
    Crossings crossings;
    uint32_t cur_item = 0;
    const bool check = settings_.check_watertight;
    auto push = [&](uint32_t pixel, double t0, double t1, const Accum& acc) {
        // Without the chain check a segment that carries nothing is not needed.
        if (!check && acc.T == 1.0 && acc.E[0] == 0.0 && acc.E[1] == 0.0 && acc.E[2] == 0.0) {
            return;
        }
        Segment s;
        s.t0 = t0;
        s.t1 = t1;
        s.T = acc.T;
        s.E[0] = acc.E[0];
        s.E[1] = acc.E[1];
        s.E[2] = acc.E[2];
        s.pixel = pixel;
        s.flags = t1 <= t0 ? Segment::kInverted : 0;
        s.source = cur_item;
        sc.segs.push_back(s);
    };
    // The ray's interval in a lattice box, clipped to the ray's range. A ray grazing the
    // box at an edge leaves a zero-length chaining link and no interval.
    auto box_interval = [&](uint32_t pixel, const Ray& ray, const LatticeBox& box, double& ta,
                            double& tb) {
        if (!lattice_box_interval(ray, box, ta, tb)) return false;
        if (tb <= ta) {
            if (tb >= ray.tmin && ta <= ray.tmax) push(pixel, ta, tb, Accum{});
            return false;
        }
        ta = std::max(ta, ray.tmin);
        tb = std::min(tb, ray.tmax);
        return ta < tb;
    };

    for (size_t bi = 0; bi < bin_size; ++bi) {
        const Item& it = items[bin[bi]];
        cur_item = bin[bi];
        const int x0 = std::max(it.x0, px0), x1 = std::min(it.x1, px1);
        const int y0 = std::max(it.y0, py0), y1 = std::min(it.y1, py1);
        if (x0 > x1 || y0 > y1) continue;
        shading = shading_for(it.level);
        if (it.kind == kRegion || it.kind == kBlock) {
            LatticeBox rbox;
            RegionMarch rc;
            if (it.kind == kRegion) {
                const RegularRegion& r = regions[it.index];
                rbox = lattice_box(h, r.level, r.cubes.lo, plus1(r.cubes.hi));
                rc = region_march(h, r);
            } else {
                const DualBlock& b = blocks_.blocks[it.index];
                rbox = lattice_box(h, b.level, b.cubes.lo, plus1(b.cubes.hi));
                rc = block_march(h, blocks_, b);
            }
            rc.clear = (*sc.clear_table)[bin[bi]].data();
            // Holes that can touch this tile's part of the region.
            sc.holes.clear();
            for (uint32_t j = it.hole_begin; j < it.hole_end; ++j) {
                const HoleInfo& hi2 = hole_table[j];
                if (hi2.x0 <= x1 && hi2.x1 >= x0 && hi2.y0 <= y1 && hi2.y1 >= y0) {
                    sc.holes.push_back(&hi2);
                }
            }
            for (int y = y0; y <= y1; ++y) {
                for (int x = x0; x <= x1; ++x) {
                    const uint32_t pix = static_cast<uint32_t>((y - py0) * tw + (x - px0));
                    const Ray& ray = sc.rays[pix];
                    double ta, tb;
                    if (!box_interval(pix, ray, rbox, ta, tb)) continue;
                    // Subtract the holes' t-intervals (same lattice planes as the stitch
                    // cells that fill them).
                    sc.cuts.clear();
                    for (const HoleInfo* ho : sc.holes) {
                        double ha, hb;
                        if (!lattice_box_interval(ray, ho->box, ha, hb)) continue;
                        ha = std::max(ha, ta);
                        hb = std::min(hb, tb);
                        if (ha < hb) sc.cuts.emplace_back(ha, hb);
                    }
                    std::sort(sc.cuts.begin(), sc.cuts.end());
                    double cur = ta;
                    size_t ci = 0;
                    for (;;) {
                        const double run_end = ci < sc.cuts.size() ? sc.cuts[ci].first : tb;
                        if (cur < run_end) {
                            Accum acc;
                            const double a = cur, b = run_end;
                            march_region(ray, a, b, rc, shading, acc, crossings);
                            push(pix, a, b, acc);
                        }
                        if (ci >= sc.cuts.size()) break;
                        cur = std::max(cur, sc.cuts[ci].second);
                        ++ci;
                    }
                }
            }
        } else {
            const CellCorners cc = mesh_.corners(cells[it.index]);
            const CellGeometry geo{cc.position.data(), cc.vertex.data()};
            const CellTriangles tris = triangulate_cell(geo);
            const bool transparent = shading.skip(cc.value.data());
            CellHit hits[6];
            // A padded bounding box rejects most rays of the screen box cheaply; the
            // padding keeps it conservative, so the exact test alone decides.
            Vec3 blo = cc.position[0], bhi = cc.position[0];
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
            for (int y = y0; y <= y1; ++y) {
                for (int x = x0; x <= x1; ++x) {
                    const uint32_t pix = static_cast<uint32_t>((y - py0) * tw + (x - px0));
                    const Ray& ray = sc.rays[pix];
                    double ba, bb;
                    if (!slab(ray, blo, bhi, ba, bb) || ba > bb) continue;
                    const int n = intersect_cell(ray, geo, tris, hits);
                    for (int k = 0; k < n; ++k) {
                        CellHit hit = hits[k];
                        if (hit.t1 <= hit.t0) {
                            // A grazed edge: keep it as a chaining link if in range.
                            if (hit.t1 < ray.tmin || hit.t0 > ray.tmax) continue;
                            push(pix, hit.t0, hit.t1, Accum{});
                            continue;
                        }
                        if (hit.t1 <= ray.tmin || hit.t0 >= ray.tmax) continue;
                        const double len = hit.t1 - hit.t0;
                        if (hit.t0 < ray.tmin) {
                            const double f = (ray.tmin - hit.t0) / len;
                            for (int q = 0; q < 3; ++q)
                                hit.s0[q] += f * (hits[k].s1[q] - hits[k].s0[q]);
                            hit.t0 = ray.tmin;
                        }
                        if (hit.t1 > ray.tmax) {
                            const double f = (hits[k].t1 - ray.tmax) / len;
                            for (int q = 0; q < 3; ++q)
                                hit.s1[q] -= f * (hits[k].s1[q] - hits[k].s0[q]);
                            hit.t1 = ray.tmax;
                        }
                        Accum acc;
                        ++crossings.all;
                        if (!transparent) {
                            integrate_cell(ray, hit, cc.position.data(), cc.value.data(), shading,
                                           acc);
                            ++crossings.shaded;
                        }
                        push(pix, hit.t0, hit.t1, acc);
                    }
                }
            }
        }
    }

    // Bucket the segments by pixel (a counting sort: linear, unlike one big sort of
    // 64-byte records), then order each pixel's few segments along the ray. A degenerate
    // (zero or inverted) link sorts by its smaller end and before a proper segment
    // starting there, so chains stay ordered.
    const size_t npix = static_cast<size_t>(tw) * (py1 - py0 + 1);
    auto& first_of = sc.first_of;
    first_of.assign(npix + 1, 0);
    for (const Segment& s : sc.segs) ++first_of[s.pixel + 1];
    for (size_t p = 0; p < npix; ++p) first_of[p + 1] += first_of[p];
    sc.cursor.assign(first_of.begin(), first_of.end() - 1);
    sc.sorted.resize(sc.segs.size());
    for (const Segment& s : sc.segs) sc.sorted[sc.cursor[s.pixel]++] = s;
    std::swap(sc.segs, sc.sorted);
    for (size_t p = 0; p < npix; ++p) {
        if (first_of[p + 1] - first_of[p] < 2) continue;
        std::sort(sc.segs.begin() + first_of[p], sc.segs.begin() + first_of[p + 1],
                  [](const Segment& a, const Segment& b) {
                      const double ka = a.key(), kb = b.key();
                      if (ka != kb) return ka < kb;
                      if (a.flags != b.flags) return a.flags > b.flags;
                      return a.t0 < b.t0;
                  });
    }
    sc.max_segs = std::max(sc.max_segs, sc.segs.size());
    stats.segments += sc.segs.size();
    stats.cell_crossings += crossings.all;
    stats.shaded_crossings += crossings.shaded;

    const auto& bg = settings_.background;
    size_t i = 0;
    const size_t n = sc.segs.size();
    for (int y = py0; y <= py1; ++y) {
        for (int x = px0; x <= px1; ++x) {
            const uint32_t pix = static_cast<uint32_t>((y - py0) * tw + (x - px0));
            if (x == settings_.debug_x && y == settings_.debug_y) {
                for (size_t j = i; j < n && sc.segs[j].pixel == pix; ++j) {
                    debug->push_back(sc.segs[j]);  // only one tile holds this pixel
                }
            }
            Accum acc;
            const size_t first = i;
            while (i < n && sc.segs[i].pixel == pix) {
                const Segment& s = sc.segs[i++];
                acc.merge(s.T, s.E);
            }
            const bool broken =
                check && i - first > 1 && !chained(sc, first, i, sc.rays[pix], check_level);
            if (broken) ++stats.unchained_pixels;
            float* out = image + (static_cast<size_t>(y) * W + x) * 4;
            out[0] = static_cast<float>(acc.E[0] + acc.T * bg[0]);
            out[1] = static_cast<float>(acc.E[1] + acc.T * bg[1]);
            out[2] = static_cast<float>(acc.E[2] + acc.T * bg[2]);
            out[3] = static_cast<float>(1.0 - acc.T + acc.T * bg[3]);
        }
    }
}

}  // namespace amrstitch
