// Mesh construction, level by level, on several threads (DESIGN.md section 4).
//
// A level's shell rows (box, then k, then j: the serial order) are cut into tasks of
// about kTaskCubes cubes. Each task emits its regions, cells and apexes into its own
// ShellOut; the outputs are appended in task order, so the cell order, every id and
// hence every image are the same for any thread count. An output is appended and freed
// as soon as every earlier one is, so what is in flight is a few tasks per thread, not
// a copy of the mesh. Tasks are planned in batches, so their list stays small too.
#include <algorithm>
#include <atomic>
#include <iterator>
#include <mutex>

#include "core/mesh.h"
#include "core/thread_pool.h"

namespace amrstitch {
namespace {

constexpr int64_t kTaskCubes = 1024;     // ~0.3 ms of work: scheduling stays negligible
constexpr size_t kTasksPerThread = 512;  // per batch: few thread starts, a short tail

}  // namespace

RegularRegion Mesh::regular_region(int l, size_t b) const {
    // Regular region: cubes whose 8 corners all lie in this box.
    const Level& lev = hierarchy_->level(l);
    const IndexBox& box = lev.boxes[b];
    RegularRegion region;
    region.level = l;
    region.box = static_cast<int>(b);
    region.cubes = {box.lo, {box.hi[0] - 1, box.hi[1] - 1, box.hi[2] - 1}};
    if (region.cubes.empty() || l >= max_level_) return region;
    const int64_t r = lev.ratio_to_finer;
    std::vector<int32_t> fine;
    hierarchy_->level(l + 1).index.query(box.grown(1).refined(r), fine);
    for (int32_t f : fine) {
        const IndexBox under = hierarchy_->level(l + 1).boxes[static_cast<size_t>(f)].coarsened(r);
        // A cube has a covered corner when its lower corner is within one cell below.
        const IndexBox hole =
            IndexBox{{under.lo[0] - 1, under.lo[1] - 1, under.lo[2] - 1}, under.hi}.intersection(
                region.cubes);
        // Keep holes disjoint: add only what earlier holes do not cover.
        std::vector<IndexBox> pieces{hole}, next;
        for (const IndexBox& earlier : region.holes) {
            next.clear();
            for (const IndexBox& p : pieces) subtract(p, earlier, next);
            pieces.swap(next);
        }
        for (const IndexBox& p : pieces) {
            if (!p.empty()) region.holes.push_back(p);
        }
    }
    return region;
}

// The shell of a box (cubes with some but not all corners in it) is the lattice range
// box.lo - 1 .. box.hi; rows run along x.
bool Mesh::next_row(int l, ShellRow& row) const {
    const std::vector<IndexBox>& boxes = hierarchy_->level(l).boxes;
    const IndexBox* box = &boxes[row.box];
    if (++row.j <= box->hi[1]) return true;
    row.j = box->lo[1] - 1;
    if (++row.k <= box->hi[2]) return true;
    if (++row.box == boxes.size()) {
        row = {boxes.size(), 0, 0};  // the end of the level
        return false;
    }
    box = &boxes[row.box];
    row.k = box->lo[2] - 1;
    row.j = box->lo[1] - 1;
    return true;
}

int64_t Mesh::row_cubes(int l, const ShellRow& row) const {
    const IndexBox& box = hierarchy_->level(l).boxes[row.box];
    const bool inner =
        row.k >= box.lo[2] && row.k < box.hi[2] && row.j >= box.lo[1] && row.j < box.hi[1];
    return inner ? 2 : box.extent(0) + 2;
}

void Mesh::build_task(int l, const ShellTask& task, ShellOut& out) const {
    const std::vector<IndexBox>& boxes = hierarchy_->level(l).boxes;
    ShellRow row = task.begin;
    auto at_end = [&] {
        return row.box == task.end.box && row.k == task.end.k && row.j == task.end.j;
    };
    while (!at_end()) {
        const IndexBox& box = boxes[row.box];
        const int b = static_cast<int>(row.box);
        if (row.k == box.lo[2] - 1 && row.j == box.lo[1] - 1) {
            RegularRegion region = regular_region(l, row.box);
            if (!region.cubes.empty()) out.regions.push_back(std::move(region));
        }
        const int64_t j = row.j, k = row.k;
        const bool inner_jk = k >= box.lo[2] && k < box.hi[2] && j >= box.lo[1] && j < box.hi[1];
        for (int64_t i = box.lo[0] - 1; i <= box.hi[0]; ++i) {
            if (inner_jk && i >= box.lo[0] && i < box.hi[0]) {
                i = box.hi[0] - 1;  // skip the regular interior of this row
                continue;
            }
            emit_shell_cube(l, b, {i, j, k}, out);
        }
        if (!next_row(l, row)) break;
    }
}

void Mesh::append(ShellOut& out, int l) {
    const auto offset = static_cast<int32_t>(apexes_.size());
    for (ExplicitCell& cell : out.cells) {
        if (cell.split()) cell.apex += offset;
    }
    cells_.insert(cells_.end(), out.cells.begin(), out.cells.end());
    apexes_.insert(apexes_.end(), out.apexes.begin(), out.apexes.end());
    regions_.insert(regions_.end(), std::make_move_iterator(out.regions.begin()),
                    std::make_move_iterator(out.regions.end()));
    folded_cubes_ += out.folded;
    int& radius = search_radius_[static_cast<size_t>(l)];
    radius = std::max(radius, out.radius);
    out = ShellOut{};  // free it now: the next batch needs the room
}

void Mesh::build_level(int l, int threads) {
    const int workers = resolve_threads(threads);
    const IndexBox& first = hierarchy_->level(l).boxes[0];
    ShellRow row{0, first.lo[2] - 1, first.lo[1] - 1};
    bool more = true;
    std::vector<ShellTask> tasks;
    std::vector<ShellOut> outs;
    std::vector<char> done;
    while (more) {
        tasks.clear();
        while (more && tasks.size() < kTasksPerThread * static_cast<size_t>(workers)) {
            ShellTask task;
            task.begin = row;
            for (int64_t cubes = 0; more && cubes < kTaskCubes;) {
                cubes += row_cubes(l, row);
                more = next_row(l, row);
            }
            task.end = row;
            tasks.push_back(task);
        }
        outs.assign(tasks.size(), ShellOut{});
        done.assign(tasks.size(), 0);
        // Finished outputs are appended as soon as all earlier ones are (in task order),
        // so only the tasks running or waiting for a slower predecessor hold memory. Only
        // the calling thread appends: the mesh's vectors then grow in one malloc arena,
        // which reuses what their growth frees.
        std::mutex mutex;
        size_t ready = 0, next = 0;  // done[0, ready) is all set; outs[0, next) appended
        std::exception_ptr error;
        std::atomic<bool> failed{false};
        // outs[0, upto) are finished; called by the calling thread (worker 0) only.
        auto append_ready = [&](size_t upto) {
            for (; next < upto; ++next) {
                // The error reported is the one a serial build meets first.
                if (outs[next].error) {
                    error = outs[next].error;
                    failed = true;
                    return;
                }
                append(outs[next], l);
            }
        };
        parallel_for(
            tasks.size(), workers,
            [&](size_t t, int worker) {
                // Built in a local: neighbouring outs[] share cache lines, and two workers
                // growing them side by side would keep stealing those lines from each other.
                ShellOut out;
                try {
                    build_task(l, tasks[t], out);
                } catch (...) {
                    out.error = std::current_exception();
                }
                outs[t] = std::move(out);
                size_t upto;
                {
                    std::lock_guard<std::mutex> lock(mutex);
                    done[t] = 1;
                    while (ready < tasks.size() && done[ready]) ++ready;
                    upto = ready;
                }
                // Outside the lock: a growing mesh vector copies itself, and the other
                // workers must not wait for that.
                if (worker == 0 && !error) append_ready(upto);
            },
            [&] { return failed.load(); });
        if (!error) append_ready(ready);  // all workers joined
        if (error) std::rethrow_exception(error);
    }
}

}  // namespace amrstitch
