// Engine benchmarks: full propagation from scratch, one drag step under the local policy, the
// whole take solved, and the insertion region, on 52 ARKit channels with N CPs each.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "arkit.hpp"
#include "core/feasibility.hpp"
#include "core/repair.hpp"
#include "mien/mien.h"
#include "support/insertion_region_oracle.hpp"

using namespace mien;
using namespace mien::bench;

namespace {

Take& take_of(int n) {
    static std::map<int, std::unique_ptr<Take>> cache;
    auto& slot = cache[n];
    if (!slot) slot = std::make_unique<Take>(make_take(n));
    return *slot;
}

void BM_BuildModel(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    for (auto _ : state) {
        Take take = make_take(n);
        benchmark::DoNotOptimize(take.model.alive_constraint_count());
    }
    state.counters["cps"] = 52.0 * n;
}

void BM_FullPropagation(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    Take& take = take_of(n);
    Feasibility f(take.model);
    for (auto _ : state) {
        ConstraintId failed = f.propagate_all();
        if (failed != kNoConstraint) state.SkipWithError("propagation failed");
        benchmark::DoNotOptimize(failed);
    }
    state.counters["variables"] = static_cast<double>(take.model.var_count());
    state.counters["constraints"] = static_cast<double>(take.model.alive_constraint_count());
    state.counters["reductions"] = static_cast<double>(f.stats().reductions) / static_cast<double>(state.iterations());
}

// Grab a key in the middle of mouthSmileLeft, compute its band, move it up by 0.05 and repair
// (its symmetric partner and neighbours follow), without committing: every step starts from
// the same good state, as every mouse move of a drag does.
void BM_DragStep(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    Take& take = take_of(n);
    Model& m = take.model;
    ChannelId c = *m.find_channel("mouthSmileLeft");
    CpId cp = m.channel(c).cps[static_cast<size_t>(n / 2)];
    const double t = m.cp_time(cp), v = m.cp_value(cp);
    size_t changed = 0;
    int64_t step = 0;
    for (auto _ : state) {
        Edit edit(m, {cp}, {MIEN_BLOCK_LOCAL, 6.0});
        double tt[] = {t + static_cast<double>(step % 2)}, vv[] = {v + 0.05 + 0.001 * static_cast<double>(step % 7)};
        if (!edit.update(tt, vv, true, nullptr)) state.SkipWithError("drag step had no repair");
        changed += edit.changes().size();
        ++step;
    }
    state.counters["changed_cps"] = static_cast<double>(changed) / static_cast<double>(state.iterations());
}

void BM_SolveBest(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    Take& take = take_of(n);
    for (auto _ : state) {
        Conflict conflict;
        auto edit = solve_model(take.model, Choice::Best, 1, conflict);
        benchmark::DoNotOptimize(edit.get());
    }
}

// The insertion region over the middle frames of mouthSmileLeft (of a symmetric pair: the
// partner is inserted too), as the Graph Editor overlay asks for it: arguments n (CPs per
// channel), engine (0: the brute force, a model copy per free frame; 1: the engine's) and
// frames. The brute force takes seconds per frame at these sizes, so it runs over fewer frames;
// compare per_point (a third of the frames have a CP and are skipped). Run with
// --benchmark_enable_random_interleaving=true so that the two alternate in one series.
void BM_InsertionRegion(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const bool by_copies = state.range(1) == 0;
    const auto frames = static_cast<double>(state.range(2));
    const Model& m = take_of(n).model;
    const ChannelId c = *m.find_channel("mouthSmileLeft");
    const double t0 = 1.5 * n - frames / 2, t1 = t0 + frames - 1;
    size_t points = 0;
    for (auto _ : state) {
        points = by_copies ? testing::insertion_region_by_copies(m, c, t0, t1).size() : insertion_region(m, c, t0, t1).size();
        benchmark::DoNotOptimize(points);
    }
    state.counters["points"] = static_cast<double>(points);
    state.counters["per_point"] = benchmark::Counter(static_cast<double>(points),
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
    state.SetLabel(by_copies ? "model copy per frame" : "engine");
}

}  // namespace

BENCHMARK(BM_BuildModel)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FullPropagation)->Arg(100)->Arg(500)->Arg(1000)->Arg(2000)->Arg(4000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DragStep)
    ->Arg(100)->Arg(500)->Arg(1000)->Arg(2000)->Arg(4000)
    ->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_SolveBest)->Arg(100)->Arg(200)->Arg(400)->Arg(1000)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_InsertionRegion)
    ->ArgNames({"n", "engine", "frames"})
    ->Args({1000, 0, 300})->Args({1000, 1, 300})
    ->Args({4000, 0, 30})->Args({4000, 1, 300})
    ->Args({16000, 0, 30})->Args({16000, 1, 300})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3);

BENCHMARK_MAIN();
