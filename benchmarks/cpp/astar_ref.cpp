// Reference C++17 A* for benchmarks/bench_astar_cpp.py: the same algorithm as the
// numba kernel in uavfire/planners/astar.py, written as a plain tight C++ search.
//
//   astar_ref MAP.3dmap SCEN.3dscen [REPEAT]
//
// prints one line
//
//   scenarios=N expansions=E seconds=S mismatches=M cpu_seconds=C
//
// N is the number of scenarios in the file; every one is solved REPEAT times
// (default 1). E is the total number of expansions over all REPEAT passes and S the
// steady_clock wall time of the solving loop only (all passes; reading the files,
// building the grid and allocating the buffers are outside it), so E / S is the
// expansion rate. M counts scenarios whose cost differs from the file's optimal
// length by more than 1e-3 (checked on every pass; a scenario counts once). C is the
// process CPU time of the same loop (on a shared machine, wall time minus the waits for a core).
//
// Algorithm, kept identical to the numba kernel so that expansion counts agree:
//  * padded grid with a one-voxel blocked border (no bounds checks);
//  * 26 moves in the kernel's order (axis moves, then 2-axis, then 3-axis; within a
//    group z-major, then y, then x); a move spanning k axes needs every voxel of its
//    2^k box other than the source free, checked against a 27-bit mask of the 3x3x3
//    block read once per expansion;
//  * cost = path length in cells, heuristic = 3D octile distance (consistent);
//  * binary heap keyed (f, g): smaller f first, equal f -> larger g first; the same
//    sift-up / sift-down as the kernel, lazy deletion of stale entries;
//  * per-voxel generation stamps (2 gen = open, 2 gen + 1 = closed), no clearing;
//  * parent stored as the move index; every solved query traces its path back, as
//    AStar.search does.
//
// Floating-point contraction is switched off so f and g are rounded exactly as in
// numba (fastmath off there): FMA would change tie-breaking and so the counts.
#pragma GCC optimize("fp-contract=off")

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <time.h>
#include <utility>
#include <vector>

namespace {

constexpr double SQRT2 = 1.4142135623730951;  // == float(np.sqrt(2.0))
constexpr double SQRT3 = 1.7320508075688772;  // == float(np.sqrt(3.0))

struct Move {
    int dx, dy, dz;
};

// MOVES of uavfire.grid: (dx, dy, dz) over dz, dy, dx in (-1, 0, 1), zero removed,
// stable-sorted by the number of axes spanned.
constexpr std::array<Move, 26> make_moves() {
    std::array<Move, 26> m{};
    int n = 0;
    for (int k = 1; k <= 3; ++k)
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    if ((dx != 0) + (dy != 0) + (dz != 0) == k) m[n++] = Move{dx, dy, dz};
    return m;
}
constexpr std::array<Move, 26> MOVES = make_moves();

constexpr uint32_t block_bit(int dx, int dy, int dz) { return 1u << ((dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)); }

// Required-free block bits: the 2^k box between source and target minus the source.
constexpr std::array<uint32_t, 26> make_required() {
    std::array<uint32_t, 26> r{};
    for (int m = 0; m < 26; ++m) {
        const Move& d = MOVES[m];
        uint32_t bits = 0;
        for (int ex = std::min(0, d.dx); ex <= std::max(0, d.dx); ++ex)
            for (int ey = std::min(0, d.dy); ey <= std::max(0, d.dy); ++ey)
                for (int ez = std::min(0, d.dz); ez <= std::max(0, d.dz); ++ez)
                    if (ex || ey || ez) bits |= block_bit(ex, ey, ez);
        r[m] = bits;
    }
    return r;
}
constexpr std::array<uint32_t, 26> REQUIRED = make_required();

constexpr int axes(int m) { return (MOVES[m].dx != 0) + (MOVES[m].dy != 0) + (MOVES[m].dz != 0); }
constexpr double step_len(int m) { return axes(m) == 1 ? 1.0 : axes(m) == 2 ? SQRT2 : SQRT3; }

inline double octile(int64_t ax, int64_t ay, int64_t az) {
    if (ax < ay) std::swap(ax, ay);
    if (ay < az) std::swap(ay, az);
    if (ax < ay) std::swap(ax, ay);
    return (double)ax + (SQRT2 - 1.0) * (double)ay + (SQRT3 - SQRT2) * (double)az;
}

struct Entry {
    double f, g;
    uint64_t v;
};

// strictly better: smaller f, or equal f and larger g
inline bool better(double f1, double g1, double f2, double g2) { return f1 < f2 || (f1 == f2 && g1 > g2); }

struct Search {
    const uint8_t* occ = nullptr;
    int64_t px = 0, py = 0;
    std::array<int64_t, 26> off{};
    std::array<int64_t, 27> boff{};
    std::vector<double> g;
    std::vector<uint8_t> pmove;
    std::vector<uint32_t> state;
    std::vector<Entry> heap;
    std::vector<uint64_t> path;
    uint32_t gen = 0;

    // One expansion's state. Raw pointers in a local struct, not members read through `this`: a store
    // through uint8_t* (pmove) may alias anything, which would force reloads.
    // try_move relaxes move M and pushes its target; the caller made room for 26.
    struct Ctx {
        double* g;
        uint8_t* pm;
        uint32_t* st;
        const int64_t* off;
        uint64_t u;
        double gu;
        int64_t ux, uy, uz, tx, ty, tz;
        uint32_t blocked, seen, closed;
    };

    template <int M>
    static inline void try_move(const Ctx& c, Entry* h, size_t& size) {
        if (c.blocked & REQUIRED[M]) return;
        const uint64_t v = c.u + (uint64_t)c.off[M];
        const uint32_t sv = c.st[v];
        if (sv == c.closed) return;
        const double ng = c.gu + step_len(M);
        if (sv == c.seen && ng >= c.g[v]) return;
        c.g[v] = ng;
        c.pm[v] = (uint8_t)M;
        c.st[v] = c.seen;
        const double nf = ng + octile(std::llabs(c.ux + MOVES[M].dx - c.tx), std::llabs(c.uy + MOVES[M].dy - c.ty),
                                      std::llabs(c.uz + MOVES[M].dz - c.tz));
        size_t i = size;
        while (i > 0) {
            size_t p = (i - 1) >> 1;
            if (better(nf, ng, h[p].f, h[p].g)) {
                h[i] = h[p];
                i = p;
            } else {
                break;
            }
        }
        h[i] = Entry{nf, ng, v};
        ++size;
    }

    template <int... M>
    static inline void all_moves(const Ctx& c, Entry* h, size_t& size, std::integer_sequence<int, M...>) {
        (try_move<M>(c, h, size), ...);
    }

    // returns expansions; cost in *cost (infinity when unreachable)
    uint64_t solve(uint64_t s, uint64_t t, double* cost) {
        ++gen;
        if (2ull * gen + 1 >= (1ull << 32)) {
            std::fill(state.begin(), state.end(), 0u);
            gen = 1;
        }
        const uint32_t seen = 2 * gen, closed = 2 * gen + 1;
        const uint8_t* occ = this->occ;
        double* g = this->g.data();
        uint8_t* pm = pmove.data();
        uint32_t* st = state.data();
        const int64_t px = this->px, py = this->py;
        int64_t off[26], boff[27];  // local copies: no reload after a byte store
        for (int m = 0; m < 26; ++m) off[m] = this->off[m];
        for (int b = 0; b < 27; ++b) boff[b] = this->boff[b];
        Entry* h = heap.data();
        size_t cap = heap.size();
        const int64_t tx = (int64_t)(t % px), ty = (int64_t)((t / px) % py), tz = (int64_t)((t / px) / py);
        const int64_t sx = (int64_t)(s % px), sy = (int64_t)((s / px) % py), sz = (int64_t)((s / px) / py);
        g[s] = 0.0;
        st[s] = seen;
        pm[s] = 255;
        h[0] = Entry{octile(std::llabs(sx - tx), std::llabs(sy - ty), std::llabs(sz - tz)), 0.0, s};
        size_t size = 1;
        uint64_t expansions = 0;
        while (size > 0) {
            const uint64_t u = h[0].v;
            const double gu = h[0].g;
            --size;
            if (size > 0) {
                const Entry last = h[size];
                size_t i = 0;
                while (true) {
                    size_t c = 2 * i + 1;
                    if (c >= size) break;
                    if (c + 1 < size && better(h[c + 1].f, h[c + 1].g, h[c].f, h[c].g)) ++c;
                    if (better(h[c].f, h[c].g, last.f, last.g)) {
                        h[i] = h[c];
                        i = c;
                    } else {
                        break;
                    }
                }
                h[i] = last;
            }
            if (st[u] == closed) continue;
            st[u] = closed;
            ++expansions;
            if (u == t) {
                *cost = gu;
                trace_back(t);
                return expansions;
            }
            uint32_t blocked = 0;
            for (int b = 0; b < 27; ++b)
                if (occ[u + (uint64_t)boff[b]] != 0) blocked |= 1u << b;
            if (size + 26 > cap) {
                cap *= 2;
                heap.resize(cap);
                h = heap.data();
            }
            const Ctx c{g, pm, st, off, u, gu, (int64_t)(u % px), (int64_t)((u / px) % py), (int64_t)((u / px) / py),
                        tx, ty, tz, blocked, seen, closed};
            all_moves(c, h, size, std::make_integer_sequence<int, 26>{});
        }
        *cost = INFINITY;
        return expansions;
    }

    void trace_back(uint64_t t) {
        path.clear();
        uint64_t v = t;
        path.push_back(v);
        while (pmove[v] != 255) {
            v -= (uint64_t)off[pmove[v]];
            path.push_back(v);
        }
    }
};

// CPU time of this process: on a shared machine it leaves out the time spent waiting for a core
double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

[[noreturn]] void die(const std::string& msg) {
    std::fprintf(stderr, "astar_ref: %s\n", msg.c_str());
    std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3 || argc > 4) die("usage: astar_ref MAP.3dmap SCEN.3dscen [REPEAT]");
    const int repeat = argc == 4 ? std::atoi(argv[3]) : 1;
    if (repeat < 1) die("REPEAT must be >= 1");

    std::ifstream mf(argv[1]);
    if (!mf) die(std::string("cannot open map ") + argv[1]);
    std::string word;
    int64_t nx, ny, nz;
    if (!(mf >> word >> nx >> ny >> nz) || word != "voxel" || nx <= 0 || ny <= 0 || nz <= 0)
        die(std::string(argv[1]) + ": expected 'voxel X Y Z' on the first line");
    Search S;
    S.px = nx + 2;
    S.py = ny + 2;
    const int64_t pz = nz + 2;
    std::vector<uint8_t> occ((size_t)(S.px * S.py * pz), 2);  // border: blocked
    auto index = [&](int64_t x, int64_t y, int64_t z) { return (uint64_t)((x + 1) + S.px * ((y + 1) + S.py * (z + 1))); };
    for (int64_t z = 0; z < nz; ++z)
        for (int64_t y = 0; y < ny; ++y)
            for (int64_t x = 0; x < nx; ++x) occ[index(x, y, z)] = 0;
    int64_t x, y, z;
    while (mf >> x >> y >> z) {
        if (x < 0 || x >= nx || y < 0 || y >= ny || z < 0 || z >= nz) die("blocked voxel outside the map");
        occ[index(x, y, z)] = 1;
    }
    if (!mf.eof()) die(std::string(argv[1]) + ": malformed voxel line");
    S.occ = occ.data();
    for (int m = 0; m < 26; ++m) S.off[m] = MOVES[m].dx + S.px * (MOVES[m].dy + S.py * MOVES[m].dz);
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) S.boff[(dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)] = dx + S.px * (dy + S.py * dz);

    struct Scen {
        uint64_t s, t;
        double optimal;
    };
    std::vector<Scen> scen;
    std::ifstream sf(argv[2]);
    if (!sf) die(std::string("cannot open scenarios ") + argv[2]);
    std::string line;
    int lineno = 0;
    while (std::getline(sf, line)) {
        ++lineno;
        std::istringstream ls(line);
        int64_t c[6];
        double opt;
        if (!(ls >> c[0] >> c[1] >> c[2] >> c[3] >> c[4] >> c[5] >> opt)) {
            if (lineno <= 2) continue;  // 'version 1' and the map name
            if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
            die(std::string(argv[2]) + ":" + std::to_string(lineno) + ": malformed scenario line");
        }
        for (int k = 0; k < 6; k += 3)
            if (c[k] < 0 || c[k] >= nx || c[k + 1] < 0 || c[k + 1] >= ny || c[k + 2] < 0 || c[k + 2] >= nz)
                die(std::string(argv[2]) + ":" + std::to_string(lineno) + ": endpoint outside the map");
        scen.push_back(Scen{index(c[0], c[1], c[2]), index(c[3], c[4], c[5]), opt});
    }

    // buffers filled (pages touched) before timing, as SearchBuffers does
    S.g.assign(occ.size(), INFINITY);
    S.pmove.assign(occ.size(), 255);
    S.state.assign(occ.size(), 0u);
    S.heap.assign(4096, Entry{0.0, 0.0, 0});
    S.path.reserve(4096);

    std::vector<char> bad(scen.size(), 0);
    uint64_t expansions = 0;
    const double c0 = cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeat; ++r)
        for (size_t i = 0; i < scen.size(); ++i) {
            double cost;
            expansions += S.solve(scen[i].s, scen[i].t, &cost);
            if (!(std::fabs(cost - scen[i].optimal) <= 1e-3)) bad[i] = 1;
        }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_seconds() - c0;
    size_t mismatches = 0;
    for (char b : bad) mismatches += b;
    std::printf("scenarios=%zu expansions=%llu seconds=%.6f mismatches=%zu cpu_seconds=%.6f\n", scen.size(),
                (unsigned long long)expansions, seconds, mismatches, cpu);
    return 0;
}
