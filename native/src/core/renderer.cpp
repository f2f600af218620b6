#include "core/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>

#include "core/chain_check.h"
#include "core/composite.h"
#include "core/pass_plan.h"
#include "core/segment_sink.h"
#include "core/thread_pool.h"
#include "core/view_levels.h"

namespace amrstitch {

namespace {

// What one worker thread reuses from tile to tile.
struct Worker {
    TileRays tile;
    SegmentSink sink;
    SegmentEmitter emitter;
    ChainCheck check;
    PassStats stats;
    Worker(const Mesh& mesh, const DualBlocks& blocks, const PassPlan& plan, bool keep_empty,
           bool exact_faces)
        : sink(keep_empty), emitter(mesh, blocks, plan, exact_faces) {}
};

void check_range(const RayRange& r, size_t npix) {
    if ((!r.near.empty() && r.near.size() != npix) || (!r.far.empty() && r.far.size() != npix)) {
        throw std::invalid_argument("render: ray range arrays must have one value per pixel");
    }
    for (const std::vector<double>* v : {&r.near, &r.far}) {
        for (double t : *v) {
            if (std::isnan(t)) throw std::invalid_argument("render: ray range contains NaN");
        }
    }
    if (r.has_box) {
        for (int k = 0; k < 3; ++k) {
            if (!std::isfinite(r.box_lo[k]) || !std::isfinite(r.box_hi[k]) ||
                !(r.box_lo[k] <= r.box_hi[k])) {
                throw std::invalid_argument("render: clip box must be finite with lo <= hi");
            }
        }
    }
}

// World distances along camera rays and the world clip box, in the mesh frame.
void to_mesh_frame(RayRange& r, const Hierarchy& h) {
    for (double& t : r.near) t /= h.frame_scale();
    for (double& t : r.far) t /= h.frame_scale();
    if (r.has_box) {
        r.box_lo = h.to_frame(r.box_lo);
        r.box_hi = h.to_frame(r.box_hi);
    }
}

}  // namespace

Renderer::Renderer(const Mesh& mesh, const Camera& camera, const TransferFunction& tf,
                   RenderSettings settings)
    : mesh_(mesh),
      blocks_(mesh.dual_blocks()),
      camera_(camera_in_mesh_frame(camera, mesh.hierarchy(), mesh.max_level())),  // issue 12
      // The renderer works in the mesh frame (Hierarchy's comment): t and lengths are in
      // frame units, so the opacity unit is converted with the camera.
      tf_(tf.with_unit(tf.unit() / mesh.hierarchy().frame_scale())),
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
    check_range(settings_.range,
                static_cast<size_t>(camera_.width()) * static_cast<size_t>(camera_.height()));
    to_mesh_frame(settings_.range, mesh_.hierarchy());
    if (settings_.max_level < -1) throw std::invalid_argument("render: max_level must be >= -1");
    if (!(settings_.min_cell_pixels >= 0) || !std::isfinite(settings_.min_cell_pixels)) {
        throw std::invalid_argument("render: min_cell_pixels must be finite and >= 0");
    }
    // The finest level present in the mesh (a mesh may be built for fewer levels), then
    // the levels the settings keep.
    finest_ = 0;
    for (const auto& r : mesh_.regular_regions()) finest_ = std::max(finest_, r.level);
    for (const auto& c : mesh_.explicit_cells()) finest_ = std::max(finest_, int(c.level));
    if (settings_.max_level >= 0) finest_ = std::min(finest_, settings_.max_level);
    // Measured only when asked for: it visits every box (0.2 us each).
    if (settings_.min_cell_pixels > 0) {
        cell_pixels_ = amrstitch::level_cell_pixels(mesh_.hierarchy(), camera_, finest_);
        finest_ = std::min(finest_, finest_level_for_view(cell_pixels_, settings_.min_cell_pixels));
    }
    if (settings_.integration == Integration::Preintegrated) {
        for (int l = 0; l <= finest_; ++l)
            preintegrated_.emplace_back(tf_, shading_for(tf_, settings_, l).style);
    }
}

Shading Renderer::shading(int level) const {
    Shading sh = shading_for(tf_, settings_, level);
    if (!preintegrated_.empty()) sh.pre = &preintegrated_[static_cast<size_t>(level)];
    return sh;
}

std::vector<int> Renderer::pass_levels(int pass) const {
    if (pass < 0 || pass > finest_) throw std::out_of_range("render: pass out of range");
    const PassLevels pl = pass_levels_of(settings_.order, pass, finest_);
    std::vector<int> out;
    for (int l = pl.coarsest; l <= pl.finest; ++l) out.push_back(l);
    return out;
}

void Renderer::tile_rays(size_t t, const TileGrid& grid, TileRays& out) const {
    grid.pixels(t, out.x0, out.y0, out.x1, out.y1);
    out.rays.resize(static_cast<size_t>(out.width()) * (out.y1 - out.y0 + 1));
    const RayRange& rr = settings_.range;
    for (int y = out.y0; y <= out.y1; ++y) {
        for (int x = out.x0; x <= out.x1; ++x) {
            Ray& r = out.rays[out.pixel(x, y)] = camera_.ray(x, y);
            if (!rr.any()) continue;
            const size_t p = static_cast<size_t>(y) * grid.width + x;
            if (!rr.near.empty()) r.cut0 = std::max(r.cut0, rr.near[p]);
            if (!rr.far.empty()) r.cut1 = std::min(r.cut1, rr.far[p]);
            if (rr.has_box) {
                double a, b;
                if (slab(r, rr.box_lo, rr.box_hi, a, b)) {
                    r.cut0 = std::max(r.cut0, a);
                    r.cut1 = std::min(r.cut1, b);
                } else {
                    r.cut0 = INFINITY;  // misses the box: empty range
                }
            }
        }
    }
}

PassResult Renderer::render_pass(int pass, RenderControl* control) const {
    std::lock_guard<std::mutex> lock(store_mutex_);
    const auto start = std::chrono::steady_clock::now();
    PassResult result;
    result.levels = pass_levels(pass);
    const PassLevels pl = pass_levels_of(settings_.order, pass, finest_);
    const bool check = settings_.check_watertight;
    // The chain check locates points in the pass's own mesh: levels c..L of the mesh of
    // the levels rendered (0..L); that is the mesh itself unless L is below its finest
    // (a top-down partial pass, or levels left out), and then it is built for the check.
    PassMesh pass_mesh{&mesh_, pl.coarsest};
    std::unique_ptr<Mesh> partial;
    if (check && pl.finest < mesh_.max_level()) {
        partial = std::make_unique<Mesh>(mesh_.shared_hierarchy(), pl.finest, settings_.threads);
        pass_mesh = {partial.get(), pl.coarsest};
    }

    const TileGrid grid(camera_.width(), camera_.height(), settings_.tile_size);
    const size_t ntiles = grid.count();
    // Reuse of the previous pass's plan and segments (pass_reuse.h).
    const bool reuse = settings_.reuse_bytes > 0 && pass > 0 && store_.pass == pass - 1 &&
                       store_.tiles.size() == ntiles;
    PassPlan plan =
        plan_pass(mesh_, blocks_, camera_, tf_, settings_, pl, reuse ? &store_.plan : nullptr);
    const TileBins bins = bin_items(plan.items, grid);
    PassStats& st = result.stats;
    for (const PassItem& it : plan.items) {
        const uint64_t n = item_cells(mesh_, blocks_, it);
        if (it.culled) {
            st.culled_cells += n;
            continue;
        }
        if (!it.on_screen()) {
            st.unseen_cells += n;
            continue;
        }
        st.cells_projected += n;
        if (it.kind == kRegion) {
            ++st.regions;
        } else {
            st.explicit_cells += n;
            if (it.kind == kBlock) ++st.dual_blocks;
        }
    }
    st.bin_bytes = bins.bytes();

    // What this pass takes from the previous one, and what it keeps for the next.
    ReuseMap map;
    if (reuse) map = match_items(store_.plan.items, plan.items, plan.earlier);
    const bool keep = settings_.reuse_bytes > 0 && pass < finest_;
    std::vector<uint8_t> next_keeps;
    if (keep) {
        const PassLevels next = pass_levels_of(settings_.order, pass + 1, finest_);
        next_keeps.resize(plan.items.size());
        for (size_t k = 0; k < plan.items.size(); ++k) {
            next_keeps[k] = item_in_pass(mesh_, blocks_, plan.items[k], next);
        }
    }
    if (!reuse) store_.clear();
    store_.pass = -1;  // valid again only once every tile is done
    if (keep) store_.tiles.resize(ntiles);
    std::atomic<size_t> kept_bytes{0};

    // Tiles in parallel.
    const size_t W = static_cast<size_t>(grid.width);
    const bool dbl = settings_.double_image;
    if (dbl) {
        result.image64.assign(W * grid.height * 4, 0.0);
    } else {
        result.image.assign(W * grid.height * 4, 0.0f);
    }
    const int nthreads = resolve_threads(settings_.threads);
    std::vector<Worker> workers;
    workers.reserve(static_cast<size_t>(nthreads));
    for (int w = 0; w < nthreads; ++w)
        workers.emplace_back(mesh_, blocks_, plan, check, settings_.faces == Faces::Exact);
    std::atomic<size_t> done{0};
    if (control) control->progress = 0.0;
    auto stop = [control]() { return control && control->cancel.load(); };
    parallel_for(
        ntiles, nthreads,
        [&](size_t t, int w) {
            Worker& wk = workers[static_cast<size_t>(w)];
            TileRays& tile = wk.tile;
            tile_rays(t, grid, tile);
            wk.sink.clear();
            wk.emitter.reset_crossings();
            StoredTile* stored = keep || reuse ? &store_.tiles[t] : nullptr;
            const bool from_store = reuse && stored->valid;
            for (uint64_t b = bins.start[t]; b < bins.start[t + 1]; ++b) {
                const uint32_t k = bins.items[b];
                if (from_store && map.status[k] == ItemReuse::Kept) continue;
                wk.emitter.emit(k, shading(plan.items[k].level), tile, wk.sink);
            }
            const size_t npix = tile.rays.size();
            if (from_store) {
                wk.stats.reused_segments += push_kept(*stored, map, npix, wk.sink);
                ++wk.stats.reused_tiles;
            }
            wk.sink.sort_by_pixel(npix);
            wk.stats.segments += wk.sink.size();
            wk.stats.cell_crossings += wk.emitter.crossings().all;
            wk.stats.shaded_crossings += wk.emitter.crossings().shaded;
            for (int y = tile.y0; y <= tile.y1; ++y) {
                for (int x = tile.x0; x <= tile.x1; ++x) {
                    const uint32_t p = tile.pixel(x, y);
                    const Segment *b = wk.sink.begin(p), *e = wk.sink.end(p);
                    if (x == settings_.debug_x && y == settings_.debug_y) {
                        result.debug_segments.assign(b, e);  // only one tile holds this pixel
                        for (const Segment* q = b; q < e; ++q) {
                            const PassItem& it = plan.items[q->source];
                            result.debug_items.emplace_back(it.kind, it.index);
                        }
                    }
                    if (check && !wk.check.chained(b, e, tile.rays[p], pass_mesh)) {
                        ++wk.stats.unchained_pixels;
                    }
                    const size_t o = (static_cast<size_t>(y) * W + x) * 4;
                    if (dbl) {
                        write_pixel(composite(b, e), settings_.background,
                                    result.image64.data() + o);
                    } else {
                        write_pixel(composite(b, e), settings_.background, result.image.data() + o);
                    }
                }
            }
            if (keep) {
                store_tile(wk.sink, npix, next_keeps, settings_.reuse_bytes, kept_bytes, *stored);
            } else if (stored) {
                stored->release();
            }
            const size_t d = ++done;
            if (control) control->progress = static_cast<double>(d) / ntiles;
        },
        stop);
    result.complete = done.load() == ntiles;
    if (keep && result.complete) {
        store_.pass = pass;
        store_.plan = std::move(plan);
    } else {
        store_.clear();  // a cancelled pass leaves tiles of two passes: nothing to build on
    }
    st.reuse_bytes = keep && result.complete ? kept_bytes.load() : 0;
    for (const Worker& wk : workers) {
        st.unchained_pixels += wk.stats.unchained_pixels;
        st.segments += wk.stats.segments;
        st.reused_segments += wk.stats.reused_segments;
        st.reused_tiles += wk.stats.reused_tiles;
        st.cell_crossings += wk.stats.cell_crossings;
        st.shaded_crossings += wk.stats.shaded_crossings;
        // Two buffers per thread: the segments and their bucketed copy.
        st.peak_segment_bytes += 2 * wk.sink.peak() * sizeof(Segment);
    }
    const double scale = mesh_.hierarchy().frame_scale();  // debug t back to world distance
    for (Segment& sg : result.debug_segments) {
        sg.t0 *= scale;
        sg.t1 *= scale;
    }
    st.watertight_checked = check;
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

}  // namespace amrstitch
