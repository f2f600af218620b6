// The machine's limit for a coherent trilinear-sample-and-composite loop, per core.
//
// Rays of an orthographic view cross one 64^3 block of float values (1 MiB: the
// working set of one region the renderer marches); every sample interpolates the
// block trilinearly, looks up colour and extinction in a 256-entry table, and is
// composited front to back with opacity 1 - exp(-tau ds) (exp by a polynomial, the
// same in every variant). No early termination, no empty-space skipping: this is the
// cost of a sample, which is what the renderer's samples per second are set against.
//
// Three kernels: "scalar" marches one ray at a time; "packet" marches 16 adjacent rays
// together as lane loops over plain arrays, for the compiler's auto-vectoriser;
// "vector16" is that packet written with 16-wide float vector extensions (one AVX-512
// register, two AVX2 or four SSE registers). Two more, "exact_scalar" and
// "exact_vector8", compute what the renderer's own samples compute, in double (see
// there; they take the renderer's series from native/src/core/segment.h): the limit for
// samples that keep today's images. bench_production.py builds this file with the core's
// Release flags (-O3 -DNDEBUG, C++17, -ffp-contract=off, -I native/src), with and without
// -fno-tree-vectorize and -march=native, and reads one line per kernel:
//     <kernel> <samples> <seconds> <checksum>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "core/segment.h"  // the renderer's series, for the exact_* kernels

namespace {

constexpr int kN = 64;       // block side in values
constexpr int kTable = 256;  // transfer-function entries
constexpr int kLanes = 16;   // rays per packet
constexpr float kDs = 0.5f;  // step in cells: two samples per cell crossing

struct Scene {
    std::vector<float> v;  // kN^3 values in [0, 1]
    float r[kTable], g[kTable], b[kTable], tau[kTable];
    float dir[3];
};

Scene make_scene() {
    Scene s;
    s.v.resize(size_t(kN) * kN * kN);
    for (int k = 0; k < kN; ++k)
        for (int j = 0; j < kN; ++j)
            for (int i = 0; i < kN; ++i) {
                float x = i / float(kN), y = j / float(kN), z = k / float(kN);
                s.v[(size_t(k) * kN + j) * kN + i] =
                    0.5f + 0.25f * std::sin(9.f * x + 3.f * y) * std::cos(7.f * z - 2.f * x) +
                    0.2f * std::sin(40.f * (x + y + z));
            }
    for (int t = 0; t < kTable; ++t) {
        float u = t / float(kTable - 1);
        s.r[t] = u;
        s.g[t] = 1.f - u;
        s.b[t] = 0.5f * u;
        s.tau[t] = 0.02f * u * u;  // per cell: a ray keeps most of its transmittance
    }
    float d[3] = {0.3f, 0.2f, 1.f};
    float n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a) s.dir[a] = d[a] / n;
    return s;
}

// exp(x) for x <= 0: 2^n by the exponent bits times a degree-5 polynomial of 2^f.
inline float exp_neg(float x) {
    float y = x * 1.44269504f;
    y = y < -126.f ? -126.f : y;
    int ni = int(y);  // truncation; minus one below zero gives floor, no libm call
    ni -= float(ni) > y;
    float f = y - float(ni);
    float p =
        1.f + f * (0.6931472f +
                   f * (0.2402265f + f * (0.05550411f + f * (0.009618129f + f * 0.001333355f))));
    int32_t bits = (ni + 127) << 23;
    float scale;
    std::memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

inline float clamp01(float x) { return x < 0.f ? 0.f : (x > 1.f ? 1.f : x); }

inline float trilinear(const float* v, float x, float y, float z) {
    int i = int(x), j = int(y), k = int(z);
    float fx = x - i, fy = y - j, fz = z - k;
    const float* c = v + ((k * kN + j) * kN + i);  // int32 offsets: gathers
    constexpr int sy = kN, sz = kN * kN;
    float c00 = c[0] + fx * (c[1] - c[0]);
    float c10 = c[sy] + fx * (c[sy + 1] - c[sy]);
    float c01 = c[sz] + fx * (c[sz + 1] - c[sz]);
    float c11 = c[sz + sy] + fx * (c[sz + sy + 1] - c[sz + sy]);
    float c0 = c00 + fy * (c10 - c00);
    float c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
}

// Origin of ray (px, py): a grid of rays 0.25 cells apart, entering at z = 0.5.
inline void origin(int px, int py, float o[3]) {
    o[0] = 4.f + 0.25f * px;
    o[1] = 4.f + 0.25f * py;
    o[2] = 0.5f;
}

// Origins of the 16 rays of the 4x4 pixel packet at (px, py), lane l at (l % 4, l / 4);
// V is a float array or a vector-extension type (both index by lane).
template <class V>
inline void packet_origins(int px, int py, V& ox, V& oy, V& oz) {
    for (int l = 0; l < kLanes; ++l) {
        float o[3];
        origin(px + l % 4, py + l / 4, o);
        ox[l] = o[0];
        oy[l] = o[1];
        oz[l] = o[2];
    }
}

int steps_for(float dir_z) {  // samples per ray that stay inside the block
    return int((kN - 2.f) / (dir_z * kDs)) - 2;
}
int steps(const Scene& s) { return steps_for(s.dir[2]); }

double scalar(const Scene& s, int side) {
    const int n = steps(s);
    double sum = 0;
    for (int py = 0; py < side; ++py)
        for (int px = 0; px < side; ++px) {
            float o[3];
            origin(px, py, o);
            float T = 1.f, cr = 0.f, cg = 0.f, cb = 0.f;
            for (int st = 0; st < n; ++st) {
                float t = (st + 0.5f) * kDs;
                float val = trilinear(s.v.data(), o[0] + t * s.dir[0], o[1] + t * s.dir[1],
                                      o[2] + t * s.dir[2]);
                int e = int(clamp01(val) * (kTable - 1));
                float a = 1.f - exp_neg(-s.tau[e] * kDs);
                float w = T * a;
                cr += w * s.r[e];
                cg += w * s.g[e];
                cb += w * s.b[e];
                T -= w;
            }
            sum += cr + cg + cb + T;
        }
    return sum;
}

double packet(const Scene& s, int side) {
    const int n = steps(s);
    double sum = 0;
    for (int py = 0; py < side; py += 4)
        for (int px = 0; px < side; px += 4) {
            float ox[kLanes], oy[kLanes], oz[kLanes];
            float T[kLanes], cr[kLanes], cg[kLanes], cb[kLanes];
            packet_origins(px, py, ox, oy, oz);
            for (int l = 0; l < kLanes; ++l) {
                T[l] = 1.f;
                cr[l] = cg[l] = cb[l] = 0.f;
            }
            for (int st = 0; st < n; ++st) {
                const float t = (st + 0.5f) * kDs;
                for (int l = 0; l < kLanes; ++l) {
                    float val = trilinear(s.v.data(), ox[l] + t * s.dir[0], oy[l] + t * s.dir[1],
                                          oz[l] + t * s.dir[2]);
                    int e = int(clamp01(val) * (kTable - 1));
                    float a = 1.f - exp_neg(-s.tau[e] * kDs);
                    float w = T[l] * a;
                    cr[l] += w * s.r[e];
                    cg[l] += w * s.g[e];
                    cb[l] += w * s.b[e];
                    T[l] -= w;
                }
            }
            for (int l = 0; l < kLanes; ++l) sum += cr[l] + cg[l] + cb[l] + T[l];
        }
    return sum;
}

// The packet with GCC/Clang vector extensions: 16 lanes per operation whatever the
// target; the compiler lowers them to the registers it may use (-march decides).
typedef float vf __attribute__((vector_size(4 * kLanes)));
typedef int32_t vi __attribute__((vector_size(4 * kLanes)));

inline vf gather(const float* p, vi off) {
    vf r;
    for (int l = 0; l < kLanes; ++l) r[l] = p[off[l]];
    return r;
}

inline vf exp_neg_v(vf x) {
    vf y = x * 1.44269504f;
    y = y < -126.f ? vf{} - 126.f : y;
    vi ni = __builtin_convertvector(y, vi);
    ni += __builtin_convertvector(ni, vf) > y;  // true is -1: floor below zero
    vf f = y - __builtin_convertvector(ni, vf);
    vf p = 1.f + f * (0.6931472f +
                      f * (0.2402265f + f * (0.05550411f + f * (0.009618129f + f * 0.001333355f))));
    vi bits = (ni + 127) << 23;
    vf scale;
    std::memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

double vector_ext(const Scene& s, int side) {
    const int n = steps(s);
    constexpr int sy = kN, sz = kN * kN;
    const float* v = s.v.data();
    double sum = 0;
    for (int py = 0; py < side; py += 4)
        for (int px = 0; px < side; px += 4) {
            vf ox, oy, oz, T = {}, cr = {}, cg = {}, cb = {};
            packet_origins(px, py, ox, oy, oz);
            T += 1.f;
            for (int st = 0; st < n; ++st) {
                const float t = (st + 0.5f) * kDs;
                vf x = ox + t * s.dir[0], y = oy + t * s.dir[1], z = oz + t * s.dir[2];
                vi i = __builtin_convertvector(x, vi), j = __builtin_convertvector(y, vi),
                   k = __builtin_convertvector(z, vi);
                vf fx = x - __builtin_convertvector(i, vf), fy = y - __builtin_convertvector(j, vf),
                   fz = z - __builtin_convertvector(k, vf);
                vi off = (k * kN + j) * kN + i;
                vf c0 = gather(v, off), c1 = gather(v, off + 1);
                vf c00 = c0 + fx * (c1 - c0);
                c0 = gather(v, off + sy), c1 = gather(v, off + sy + 1);
                vf c10 = c0 + fx * (c1 - c0);
                c0 = gather(v, off + sz), c1 = gather(v, off + sz + 1);
                vf c01 = c0 + fx * (c1 - c0);
                c0 = gather(v, off + sz + sy), c1 = gather(v, off + sz + sy + 1);
                vf c11 = c0 + fx * (c1 - c0);
                vf a0 = c00 + fy * (c10 - c00), a1 = c01 + fy * (c11 - c01);
                vf val = a0 + fz * (a1 - a0);
                val = val < 0.f ? vf{} : val;
                val = val > 1.f ? vf{} + 1.f : val;
                vi e = __builtin_convertvector(val * float(kTable - 1), vi);
                vf a = 1.f - exp_neg_v(-gather(s.tau, e) * kDs);
                vf w = T * a;
                cr += w * gather(s.r, e);
                cg += w * gather(s.g, e);
                cb += w * gather(s.b, e);
                T -= w;
            }
            for (int l = 0; l < kLanes; ++l) sum += cr[l] + cg[l] + cb[l] + T[l];
        }
    return sum;
}

// ------------------------------------------------------------ the renderer's own sample
// What one of the renderer's samples computes, which its images fix operation by
// operation (integrate.h, transfer_function.h, segment.h): double values, a 256-entry
// RGBA table interpolated linearly, the slab opacity o = 1 - (1 - a)^ds as
// -expm1(ds log1p(-a)) by short series where they are small and libm's log / exp
// elsewhere, compositing in double. "exact_scalar" marches one ray at a time;
// "exact_vector8" marches 8 adjacent rays of a row with 8-wide double vector
// extensions, calling libm per lane only where a series does not apply, so every lane
// computes the scalar kernel's values bit for bit (the checksums are equal).
constexpr int kExactLanes = 8;
constexpr double kUnitDs = 0.01;  // ds in units of alpha's slab: 0.02 per cell, 2 samples

struct ExactScene {
    std::vector<double> v;   // kN^3 values in [0, 1]
    double rgba[kTable][4];  // straight colour and alpha per unit length
    double dir[3];
};

ExactScene make_exact_scene(const Scene& f) {
    ExactScene s;
    s.v.assign(f.v.begin(), f.v.end());
    for (int t = 0; t < kTable; ++t) {
        const double u = t / double(kTable - 1);
        s.rgba[t][0] = u;
        s.rgba[t][1] = 1 - u;
        s.rgba[t][2] = 0.5 * u;
        s.rgba[t][3] = 0.9 * u * u;  // most samples take log(1 - a), then the series opacity
    }
    for (int a = 0; a < 3; ++a) s.dir[a] = f.dir[a];
    return s;
}

inline double trilinear_d(const double* v, double x, double y, double z) {
    const int i = int(x), j = int(y), k = int(z);
    const double fx = x - i, fy = y - j, fz = z - k;
    const double* c = v + ((k * kN + j) * kN + i);
    constexpr int sy = kN, sz = kN * kN;
    const double a = c[0] + fx * (c[1] - c[0]);
    const double b = c[sy] + fx * (c[sy + 1] - c[sy]);
    const double cc = c[sz] + fx * (c[sz + 1] - c[sz]);
    const double d = c[sz + sy] + fx * (c[sz + sy + 1] - c[sz + sy]);
    const double e = a + fy * (b - a);
    const double g = cc + fy * (d - cc);
    return e + fz * (g - e);
}

double exact_scalar(const ExactScene& s, int side) {
    const int n = steps_for(s.dir[2]);
    double sum = 0;
    for (int py = 0; py < side; ++py)
        for (int px = 0; px < side; ++px) {
            const double ox = 4.0 + 0.25 * px, oy = 4.0 + 0.25 * py, oz = 0.5;
            double T = 1, er = 0, eg = 0, eb = 0;
            for (int st = 0; st < n; ++st) {
                const double t = (st + 0.5) * kDs;
                const double val = trilinear_d(s.v.data(), ox + t * s.dir[0], oy + t * s.dir[1],
                                               oz + t * s.dir[2]);
                double f = val * (kTable - 1);
                f = f > 0 ? f : 0;
                f = f < kTable - 1 ? f : kTable - 1;
                const int e = int(f) < kTable - 1 ? int(f) : kTable - 2;
                const double w = f - e;
                double c[4];
                for (int q = 0; q < 4; ++q)
                    c[q] = s.rgba[e][q] + w * (s.rgba[e + 1][q] - s.rgba[e][q]);
                const double a = c[3];
                if (!(a > 0)) continue;
                const double lg =
                    a < amrstitch::kLogSeriesBelow ? amrstitch::log1m_series(a) : std::log(1.0 - a);
                const double o = amrstitch::opacity_of(kUnitDs * lg);
                const double wt = T * o;
                er += wt * c[0];
                eg += wt * c[1];
                eb += wt * c[2];
                T *= 1.0 - o;
            }
            sum += er + eg + eb + T;
        }
    return sum;
}

typedef double vd __attribute__((vector_size(8 * kExactLanes)));
typedef int64_t vl __attribute__((vector_size(8 * kExactLanes)));

double exact_vector8(const ExactScene& s, int side) {
    const int n = steps_for(s.dir[2]);
    constexpr int sy = kN, sz = kN * kN;
    const double* v = s.v.data();
    double sum = 0;
    for (int py = 0; py < side; ++py)
        for (int px = 0; px < side; px += kExactLanes) {
            vd ox, oy = {}, oz = {}, T = {}, er = {}, eg = {}, eb = {};
            for (int l = 0; l < kExactLanes; ++l) ox[l] = 4.0 + 0.25 * (px + l);
            oy += 4.0 + 0.25 * py;
            oz += 0.5;
            T += 1.0;
            for (int st = 0; st < n; ++st) {
                const double t = (st + 0.5) * kDs;
                const vd x = ox + t * s.dir[0], y = oy + t * s.dir[1], z = oz + t * s.dir[2];
                const vl i = __builtin_convertvector(x, vl), j = __builtin_convertvector(y, vl),
                         k = __builtin_convertvector(z, vl);
                const vd fx = x - __builtin_convertvector(i, vd),
                         fy = y - __builtin_convertvector(j, vd),
                         fz = z - __builtin_convertvector(k, vd);
                const vl off = (k * kN + j) * kN + i;
                vd c0, c1, c2, c3, c4, c5, c6, c7;
                for (int l = 0; l < kExactLanes; ++l) {
                    const double* c = v + off[l];
                    c0[l] = c[0], c1[l] = c[1], c2[l] = c[sy], c3[l] = c[sy + 1];
                    c4[l] = c[sz], c5[l] = c[sz + 1], c6[l] = c[sz + sy], c7[l] = c[sz + sy + 1];
                }
                const vd a = c0 + fx * (c1 - c0), b = c2 + fx * (c3 - c2);
                const vd cc = c4 + fx * (c5 - c4), d = c6 + fx * (c7 - c6);
                const vd e1 = a + fy * (b - a), g = cc + fy * (d - cc);
                const vd val = e1 + fz * (g - e1);
                vd f = val * double(kTable - 1);
                f = f > 0 ? f : vd{};
                f = f < kTable - 1 ? f : vd{} + double(kTable - 1);
                vl e = __builtin_convertvector(f, vl);
                e = e < kTable - 1 ? e : vl{} + (kTable - 2);
                const vd w = f - __builtin_convertvector(e, vd);
                vd c[4];
                for (int q = 0; q < 4; ++q) {
                    vd lo, hi;
                    for (int l = 0; l < kExactLanes; ++l) {
                        lo[l] = s.rgba[e[l]][q];
                        hi[l] = s.rgba[e[l] + 1][q];
                    }
                    c[q] = lo + w * (hi - lo);
                }
                const vd al = c[3];
                // Series where they apply, libm in the lanes where they do not.
                vd lg = amrstitch::log1m_series(al);
                for (int l = 0; l < kExactLanes; ++l)
                    if (!(al[l] < amrstitch::kLogSeriesBelow)) lg[l] = std::log(1.0 - al[l]);
                const vd xo = kUnitDs * lg;
                vd o = amrstitch::opacity_series(xo);
                for (int l = 0; l < kExactLanes; ++l)
                    if (!(xo[l] > amrstitch::kOpacitySeriesAbove)) o[l] = 1.0 - std::exp(xo[l]);
                o = al > 0 ? o : vd{};  // a sample of alpha 0 composites nothing
                const vd wt = T * o;
                er += wt * c[0];
                eg += wt * c[1];
                eb += wt * c[2];
                T *= 1.0 - o;
            }
            for (int l = 0; l < kExactLanes; ++l) sum += er[l] + eg[l] + eb[l] + T[l];
        }
    return sum;
}

template <class S, class F>
void run(const char* name, const S& s, F kernel, int nsteps) {
    const int side = 256;  // 65,536 rays
    const double samples = double(side) * side * nsteps;
    double best = 1e300, check = 0;
    for (int rep = 0; rep < 5; ++rep) {  // best of 5: the machine is shared
        auto t0 = std::chrono::steady_clock::now();
        check = kernel(s, side);
        double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (sec < best) best = sec;
    }
    std::printf("%s %.0f %.6f %.17g\n", name, samples, best, check);
}

}  // namespace

int main() {
    Scene s = make_scene();
    run("scalar", s, scalar, steps(s));
    run("packet", s, packet, steps(s));
    run("vector16", s, vector_ext, steps(s));
    const ExactScene x = make_exact_scene(s);
    run("exact_scalar", x, exact_scalar, steps(s));
    run("exact_vector8", x, exact_vector8, steps(s));
    return 0;
}
