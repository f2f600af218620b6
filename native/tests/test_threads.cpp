// The multithreaded parts, driven from C++ so that ThreadSanitizer sees every thread:
// the thread pool, a render with several threads (equal bit for bit to one thread), a
// render cancelled from another thread, and concurrent first use of the Mesh's lazy
// lookup tables. `.ci/dev.sh sanitize` runs these (Threads.*) under TSan.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/camera.h"
#include "core/hierarchy.h"
#include "core/mesh.h"
#include "core/renderer.h"
#include "core/thread_pool.h"
#include "core/transfer_function.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::two_levels;

TransferFunction ramp() {
    return TransferFunction({{0.1, 0.2, 0.9, 0.05}, {0.9, 0.9, 0.1, 0.3}, {1.0, 0.2, 0.1, 0.6}},
                            0.0, 2.2, false);
}

RenderSettings settings(int threads) {
    RenderSettings s;
    s.threads = threads;
    s.tile_size = 8;  // many tiles for a small image: threads really share the work
    s.mapping = Mapping::Exact;
    return s;
}

Camera view() { return Camera::look_at({12, -9, 10}, {4, 4, 4}, {0, 0, 1}, 40, 64, 48); }

TEST(Threads, ParallelForRunsEveryItemOnce) {
    std::vector<std::atomic<int>> seen(1000);
    parallel_for(seen.size(), 4, [&](size_t i, int worker) {
        ASSERT_GE(worker, 0);
        ASSERT_LT(worker, 4);
        seen[i].fetch_add(1);
    });
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
}

TEST(Threads, ParallelForRethrowsTheFirstError) {
    std::atomic<int> ran{0};
    EXPECT_THROW(parallel_for(1000, 4,
                              [&](size_t i, int) {
                                  ran.fetch_add(1);
                                  if (i == 10) throw std::runtime_error("item 10");
                                  // Items take long against the throw's unwinding, so the
                                  // check does not depend on how threads are scheduled.
                                  std::this_thread::sleep_for(std::chrono::milliseconds(2));
                              }),
                 std::runtime_error);
    EXPECT_LT(ran.load(), 100);  // the others stop taking new items
}

TEST(Threads, RenderWithFourThreadsEqualsOneThread) {
    const auto h = two_levels();
    const Mesh mesh(h, -1);
    const TransferFunction tf = ramp();
    const Renderer one(mesh, view(), tf, settings(1));
    const Renderer four(mesh, view(), tf, settings(4));
    ASSERT_EQ(one.num_passes(), 2);
    for (int pass = 0; pass < one.num_passes(); ++pass) {
        const PassResult a = one.render_pass(pass, nullptr);
        const PassResult b = four.render_pass(pass, nullptr);
        ASSERT_EQ(a.image.size(), b.image.size());
        EXPECT_EQ(a.image, b.image) << "pass " << pass;
        EXPECT_EQ(a.stats.segments, b.stats.segments);
        double alpha = 0;
        for (size_t i = 3; i < a.image.size(); i += 4) alpha += a.image[i];
        EXPECT_GT(alpha, 10.0);  // the volume is really on screen
    }
}

// Passes built on the previous pass's segments (pass_reuse.h), on four threads, equal
// the passes rendered from scratch, in both orders.
TEST(Threads, ReusedPassesEqualPassesFromScratch) {
    const auto h = two_levels();
    const Mesh mesh(h, -1);
    for (PassOrder order : {PassOrder::TopDown, PassOrder::BottomUp}) {
        RenderSettings s = settings(4);
        s.order = order;
        const Renderer reusing(mesh, view(), ramp(), s);
        s.reuse_bytes = 0;
        const Renderer fresh(mesh, view(), ramp(), s);
        for (int pass = 0; pass < reusing.num_passes(); ++pass) {
            const PassResult a = reusing.render_pass(pass, nullptr);
            const PassResult b = fresh.render_pass(pass, nullptr);
            EXPECT_EQ(a.image, b.image) << "pass " << pass;
            EXPECT_EQ(a.stats.segments, b.stats.segments);
            if (pass > 0) {
                EXPECT_GT(a.stats.reused_segments, 0u);
            }
            EXPECT_EQ(b.stats.reused_segments, 0u);
        }
    }
}

TEST(Threads, WatertightCheckWithFourThreads) {
    const auto h = two_levels();
    const Mesh mesh(h, -1);
    RenderSettings s = settings(4);
    s.check_watertight = true;
    const Renderer r(mesh, view(), ramp(), s);
    const PassResult res = r.render_pass(r.num_passes() - 1, nullptr);
    EXPECT_TRUE(res.stats.watertight_checked);
    EXPECT_EQ(res.stats.unchained_pixels, 0u);
}

TEST(Threads, CancelFromAnotherThreadStopsThePass) {
    const auto h = two_levels();
    const Mesh mesh(h, -1);
    const Renderer r(mesh, view(), ramp(), settings(4));
    RenderControl control;
    std::thread canceller([&] {
        while (control.progress.load() == 0.0) std::this_thread::yield();
        control.cancel = true;
    });
    const PassResult res = r.render_pass(r.num_passes() - 1, &control);
    canceller.join();
    // Either the pass finished before the flag was seen, or it says it is incomplete
    // (and then not every tile reported progress). A fresh control renders it all.
    if (!res.complete) {
        EXPECT_LT(control.progress.load(), 1.0);
    }
    EXPECT_EQ(res.image.size(), 64u * 48u * 4u);
    RenderControl fresh;
    EXPECT_TRUE(r.render_pass(r.num_passes() - 1, &fresh).complete);
}

// The mesh build splits each level's shell rows into tasks on several threads; the
// cells, their order and every corner must equal the serial build's.
TEST(Threads, MeshBuiltOnFourThreadsEqualsOneThread) {
    const auto h = two_levels();
    const Mesh serial(h, -1, 1), parallel(h, -1, 4);
    ASSERT_EQ(serial.explicit_cells().size(), parallel.explicit_cells().size());
    ASSERT_EQ(serial.regular_regions().size(), parallel.regular_regions().size());
    for (size_t i = 0; i < serial.explicit_cells().size(); ++i) {
        const ExplicitCell& a = serial.explicit_cells()[i];
        const ExplicitCell& b = parallel.explicit_cells()[i];
        ASSERT_EQ(a.cube, b.cube) << "cell " << i;
        ASSERT_EQ(a.level, b.level) << "cell " << i;
        ASSERT_EQ(a.shape, b.shape) << "cell " << i;
        ASSERT_EQ(a.apex, b.apex) << "cell " << i;
        const CellCorners ca = serial.corners(a), cb = parallel.corners(b);
        ASSERT_EQ(ca.position, cb.position) << "cell " << i;
        ASSERT_EQ(ca.value, cb.value) << "cell " << i;
    }
    for (size_t r = 0; r < serial.regular_regions().size(); ++r)
        EXPECT_EQ(serial.regular_regions()[r].holes.size(),
                  parallel.regular_regions()[r].holes.size());
}

TEST(Threads, ConcurrentFirstSampleOfTheMesh) {
    const auto h = two_levels();
    const Mesh serial_mesh(h, -1), shared_mesh(h, -1);
    std::vector<Vec3> points;  // world points, in the mesh frame (Hierarchy::to_frame)
    for (int i = 0; i < 400; ++i) {
        points.push_back(
            h->to_frame({0.6 + 6.8 * ((i * 37) % 101) / 101.0, 0.6 + 6.8 * ((i * 53) % 97) / 97.0,
                         0.6 + 6.8 * ((i * 71) % 89) / 89.0}));
    }
    std::vector<double> want(points.size());
    for (size_t i = 0; i < points.size(); ++i) want[i] = serial_mesh.sample(points[i]);
    // Four threads make the first calls at once: the lookup tables and dual blocks are
    // built lazily under std::call_once.
    std::vector<double> got(points.size());
    std::vector<std::thread> pool;
    for (int w = 0; w < 4; ++w) {
        pool.emplace_back([&, w] {
            (void)shared_mesh.dual_blocks();
            for (size_t i = static_cast<size_t>(w); i < points.size(); i += 4) {
                got[i] = shared_mesh.sample(points[i]);
            }
        });
    }
    for (auto& t : pool) t.join();
    for (size_t i = 0; i < points.size(); ++i) {
        EXPECT_FALSE(std::isnan(want[i])) << i;
        EXPECT_EQ(got[i], want[i]) << i;
    }
}

}  // namespace
}  // namespace amrstitch
