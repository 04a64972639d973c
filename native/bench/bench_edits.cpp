// What the edits around a drag cost on a long take, through the C ABI alone (so the same
// file builds against any version of the library, for before/after series): loading a take,
// inserting and removing a key (also next to coupled channels and time windows), adding and
// removing a local constraint, withdrawing and posing a requirement set on one channel (also on
// a short channel beside long ones), over a second of one channel and over every channel, and
// many such cycles in a row. 52 ARKit channels of N keys each, three frames apart, with a range
// on every key and a speed limit between neighbours.
#include <benchmark/benchmark.h>

#include <ctime>
#include <cmath>
#include <malloc.h>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mien/mien.h"

namespace {

const char* kRequirements = R"(set = "physical"
source = "physical"

[[requirement]]
name = "range"
scope = "general"
constraint = "v in [0, 0.95]"

[[requirement]]
name = "speed"
scope = "general"
constraint = "(v1 - v0) / (t1 - t0) in [-15/s, 15/s]"
)";

const char* kJawSet = R"(set = "jaw"
source = "storyboard"

[[requirement]]
name = "jaw-limit"
scope = "channel"
channel = "ch17"
constraint = "v <= 0.9"
)";

void expect_ok(mien_status s, benchmark::State* state, const char* what) {
    if (s != MIEN_OK && state) state->SkipWithError((std::string(what) + ": " + mien_last_error()).c_str());
}

// Bytes malloc has handed out and not taken back: small blocks and the large ones it maps
// separately (a model's big arrays), which uordblks alone leaves out.
// CPU time of this thread in ms: on a shared machine wall time per thousand cycles swings 2x.
double thread_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// What the heap holds for the models: less the destroyed models' blocks the engine keeps for
// reuse (mien_memory_kept), which the heap counts as in use.
size_t heap_in_use() {
    const auto info = mallinfo2();
    return info.uordblks + info.hblkhd - static_cast<size_t>(mien_memory_kept());
}

struct Take {
    mien_model* m = nullptr;
    int n = 0;
    std::vector<std::vector<mien_cp_id>> ids;
    ~Take() { mien_model_destroy(m); }
};

std::vector<double> channel_values(int c, int n) {
    std::vector<double> v(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) v[static_cast<size_t>(j)] = 0.45 + 0.4 * std::sin(0.37 * c + 0.05 * j);
    return v;
}

// The take: channels first, requirements, then every channel's keys (as the add-on starts).
std::unique_ptr<Take> make_take(int n, benchmark::State* state) {
    auto take = std::make_unique<Take>();
    take->n = n;
    mien_model_options o;
    mien_model_options_default(&o);
    o.time_min = -10;
    o.time_max = 3.0 * n + 10;
    expect_ok(mien_model_create(&o, &take->m), state, "create");
    for (int c = 0; c < 52; ++c) {
        mien_channel_id id = -1;
        const std::string name = "ch" + std::to_string(c);
        expect_ok(mien_channel_add(take->m, name.c_str(), 0, 1, 0, &id), state, "channel");
    }
    expect_ok(mien_requirements_load_string(take->m, kRequirements, "physical.toml"), state, "requirements");
    std::vector<double> t(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) t[static_cast<size_t>(j)] = 3.0 * j;
    take->ids.resize(52);
    for (int c = 0; c < 52; ++c) {
        const std::vector<double> v = channel_values(c, n);
        take->ids[static_cast<size_t>(c)].resize(static_cast<size_t>(n));
        expect_ok(mien_channel_set_cps(take->m, c, t.data(), v.data(), n, take->ids[static_cast<size_t>(c)].data()),
                  state, "set_cps");
    }
    return take;
}

Take& cached_take(int n) {
    static std::map<int, std::unique_ptr<Take>> cache;
    auto& slot = cache[n];
    if (!slot) slot = make_take(n, nullptr);
    return *slot;
}

// Loading the take into a new model: with state.range(1) the blocks the destroyed model left
// are reused (a take loaded again); without, they are freed first, so each load is a first one.
void BM_LoadTake(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const bool again = state.range(1) != 0;
    double bytes = 0;
    for (auto _ : state) {
        state.PauseTiming();
        if (!again) mien_memory_release();
        state.ResumeTiming();
        const size_t before = heap_in_use();
        auto take = make_take(n, &state);
        bytes = static_cast<double>(heap_in_use() - before);
        benchmark::DoNotOptimize(take->m);
        state.PauseTiming();
        take.reset();
        state.ResumeTiming();
    }
    state.counters["cps"] = 52.0 * n;
    state.counters["bytes_per_cp"] = bytes / (52.0 * n);
}

const mien_blocking_policy kLocal{MIEN_BLOCK_LOCAL, 24.0};

// A storyboard requirement on one channel over frames [start, end].
std::string fmt_window(int w, const char* channel, double start, double end) {
    return "\n[[requirement]]\nname = \"window " + std::to_string(w) + "\"\nscope = \"channel\"\nchannel = \"" + channel + "\"\n" +
           "during = [" + std::to_string(start) + ", " + std::to_string(end) + "]\nconstraint = \"v in [0, 0.99]\"\n";
}

// One key inserted on ch20 between two in the middle, then removed again.
void time_insert_remove(benchmark::State& state, Take& take) {
    const double frame = 3.0 * (take.n / 2) + 1;
    for (auto _ : state) {
        mien_cp_id id = -1;
        expect_ok(mien_cp_insert(take.m, 20, frame, 0.45 + 0.4 * std::sin(0.37 * 20 + 0.05 * (take.n / 2)), &kLocal, &id),
                  &state, "insert");
        expect_ok(mien_cp_remove(take.m, id, &kLocal), &state, "remove");
    }
    state.counters["ops_per_iteration"] = 2;
}

void BM_InsertRemove(benchmark::State& state) { time_insert_remove(state, cached_take(static_cast<int>(state.range(0)))); }

// Requirements beside the take's general ones that an insertion or a removal has to follow:
// the two lip corners (ch20, ch21) coupled key by key, in value and in time (as the Live Link
// Face take's symmetry requirements are), and storyboard requirements over short windows of
// the take on ch20 (as lip-sync lays them).
const char* kCoupledSet = R"(set = "coupled"
source = "repertoire"

[[requirement]]
name = "corners"
scope = "coupled"
channels = ["ch20", "ch21"]
constraints = ["v0 - v1 in [-0.9, 0.9]", "t0 - t1 in [0, 0]"]
)";

std::string windows_set(int n) {
    std::string text = "set = \"windows\"\nsource = \"storyboard\"\n";
    for (int w = 0; w < 20; ++w) {
        const double start = 3.0 * n * w / 20;
        text += fmt_window(w, "ch20", start, start + 30);
    }
    return text;
}

// A storyboard requirement over one second in the middle of ch17.
std::string jaw_window_set(int n) {
    return "set = \"jaw window\"\nsource = \"storyboard\"\n" + fmt_window(0, "ch17", 1.5 * n, 1.5 * n + 30);
}

// Takes with one of those sets loaded (state.range(1): 0 none, 1 coupled, 2 windows, 3 the jaw
// window), by N.
Take& take_beside(int n, int beside) {
    static std::map<std::pair<int, int>, std::unique_ptr<Take>> cache;
    auto& slot = cache[{n, beside}];
    if (!slot) {
        slot = make_take(n, nullptr);
        const std::string set = beside == 1 ? kCoupledSet : beside == 2 ? windows_set(n) : beside == 3 ? jaw_window_set(n) : "";
        if (!set.empty()) expect_ok(mien_requirements_load_string(slot->m, set.c_str(), "beside.toml"), nullptr, "set beside");
    }
    return *slot;
}

// The same, with those beside.
void BM_InsertRemoveBeside(benchmark::State& state) {
    time_insert_remove(state, take_beside(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
}

// A local value range on one key, added (the animation is repaired) and removed.
void BM_LocalAddRemove(benchmark::State& state) {
    Take& take = cached_take(static_cast<int>(state.range(0)));
    const mien_cp_id cp = take.ids[30][static_cast<size_t>(take.n / 2)];
    for (auto _ : state) {
        mien_requirement_id id = -1;
        expect_ok(mien_local_add(take.m, "hold", MIEN_LOCAL_VALUE_RANGE, &cp, 1, 0, 1, &kLocal, &id), &state, "local");
        expect_ok(mien_requirement_remove(take.m, id), &state, "remove requirement");
    }
    state.counters["ops_per_iteration"] = 2;
}

// A cached take with the one-channel set loaded.
Take& take_with_jaw_set(benchmark::State& state) {
    Take& take = cached_take(static_cast<int>(state.range(0)));
    static std::map<mien_model*, bool> loaded;
    if (!loaded[take.m]) {
        expect_ok(mien_requirements_load_string(take.m, kJawSet, "jaw.toml"), &state, "jaw set");
        loaded[take.m] = true;
    }
    return take;
}

// A set of one requirement on one channel, withdrawn and posed again.
void BM_WithdrawPose(benchmark::State& state) {
    Take& take = take_with_jaw_set(state);
    for (auto _ : state) {
        expect_ok(mien_set_posed(take.m, "jaw", 0), &state, "withdraw");
        expect_ok(mien_set_posed(take.m, "jaw", 1), &state, "pose");
    }
    state.counters["ops_per_iteration"] = 2;
}

// Set `set` withdrawn and posed again each iteration, only one half timed: withdrawing
// (state.range(1) = 0) or posing (1).
void time_withdraw_or_pose(benchmark::State& state, mien_model* m, const char* set) {
    const int timed = static_cast<int>(state.range(1));
    for (auto _ : state) {
        for (const int posed : {0, 1}) {
            if (posed != timed) state.PauseTiming();
            expect_ok(mien_set_posed(m, set, posed), &state, posed ? "pose" : "withdraw");
            if (posed != timed) state.ResumeTiming();
        }
    }
}

// The same, one half timed.
void BM_WithdrawOrPose(benchmark::State& state) {
    Take& take = take_with_jaw_set(state);
    time_withdraw_or_pose(state, take.m, "jaw");
    // One constraint per key of the channel: its cost per key stays, the keys grow with N.
    state.counters["keys_per_second"] = benchmark::Counter(take.n, benchmark::Counter::kIsIterationInvariantRate);
}

// The same requirement over the whole of a channel that keeps 1000 keys while the other 51
// grow to N: what it covers, not the take.
void BM_WithdrawOrPoseShortChannel(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    static std::map<int, std::unique_ptr<Take>> cache;
    auto& slot = cache[n];
    if (!slot) {
        slot = make_take(n, nullptr);
        constexpr int kShort = 1000;
        std::vector<double> t(kShort);
        for (int j = 0; j < kShort; ++j) t[static_cast<size_t>(j)] = 3.0 * j;
        const std::vector<double> v = channel_values(17, kShort);
        expect_ok(mien_channel_set_cps(slot->m, 17, t.data(), v.data(), kShort, nullptr), nullptr, "short channel");
        expect_ok(mien_requirements_load_string(slot->m, kJawSet, "jaw.toml"), nullptr, "jaw set");
    }
    time_withdraw_or_pose(state, slot->m, "jaw");
}

// A set of one requirement over a second of one channel, withdrawn and posed again, one half
// timed: what it covers, not the take.
void BM_WithdrawOrPoseWindow(benchmark::State& state) {
    time_withdraw_or_pose(state, take_beside(static_cast<int>(state.range(0)), 3).m, "jaw window");
}

// The set every key is under (a range on each key, a speed limit between neighbours, on all
// 52 channels), withdrawn and posed again: what undoing or redoing its withdrawal costs.
void BM_WithdrawPoseAll(benchmark::State& state) {
    Take& take = cached_take(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        expect_ok(mien_set_posed(take.m, "physical", 0), &state, "withdraw");
        expect_ok(mien_set_posed(take.m, "physical", 1), &state, "pose");
    }
    state.counters["ops_per_iteration"] = 2;
}

// The same, one half timed.
void BM_WithdrawOrPoseAll(benchmark::State& state) {
    Take& take = cached_take(static_cast<int>(state.range(0)));
    time_withdraw_or_pose(state, take.m, "physical");
    state.counters["constraints"] = 52.0 * (2 * take.n - 1);
}

// 10,000 random cycles (insert, remove, a one-key change, a local constraint added and
// removed, and every tenth cycle a one-channel set withdrawn and posed), on a fresh take: the
// CPU time of the last thousand against the first, and
// the heap in use at the end against after the first thousand (the first edits fill the
// per-thread pools of scratch buffers, a few MB sized to the model, which are then reused).
void BM_ManyCycles(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    for (auto _ : state) {
        state.PauseTiming();
        auto take = make_take(n, &state);
        expect_ok(mien_requirements_load_string(take->m, kJawSet, "jaw.toml"), &state, "jaw set");
        std::mt19937_64 rng(1);
        const size_t heap_start = heap_in_use();
        size_t heap_warm = 0;
        std::vector<double> thousand;
        double clock_start = thread_cpu_ms();
        state.ResumeTiming();
        for (int cycle = 1; cycle <= 10000; ++cycle) {
            const int c = static_cast<int>(rng() % 52);
            const int j = 1 + static_cast<int>(rng() % static_cast<uint64_t>(n - 2));
            const double value = 0.45 + 0.4 * std::sin(0.37 * c + 0.05 * j);
            mien_cp_id id = -1;
            if (mien_cp_insert(take->m, c, 3.0 * j + 1, value, &kLocal, &id) == MIEN_OK)
                mien_cp_remove(take->m, id, &kLocal);
            const mien_cp_id cp = take->ids[static_cast<size_t>(c)][static_cast<size_t>(j)];
            const double nan = std::nan(""), moved = value + 0.01 * ((cycle % 3) - 1);
            mien_change(take->m, &cp, &nan, &moved, 1, &kLocal);
            mien_requirement_id local = -1;
            if (mien_local_add(take->m, "hold", MIEN_LOCAL_VALUE_RANGE, &cp, 1, 0, 1, &kLocal, &local) == MIEN_OK)
                mien_requirement_remove(take->m, local);
            if (cycle % 10 == 0) {
                expect_ok(mien_set_posed(take->m, "jaw", 0), &state, "withdraw");
                expect_ok(mien_set_posed(take->m, "jaw", 1), &state, "pose");
            }
            if (cycle == 1000) heap_warm = heap_in_use();
            if (cycle % 1000 == 0) {
                const double now = thread_cpu_ms();
                thousand.push_back(now - clock_start);
                clock_start = now;
            }
        }
        state.PauseTiming();
        state.counters["first_1000_ms"] = thousand.front();
        state.counters["last_1000_ms"] = thousand.back();
        state.counters["last_over_first"] = thousand.back() / thousand.front();
        const auto end = static_cast<double>(heap_in_use());
        state.counters["heap_mb_start"] = static_cast<double>(heap_start) / 1e6;
        state.counters["heap_growth_pct"] = 100.0 * (end - static_cast<double>(heap_warm)) / static_cast<double>(heap_warm);
        take.reset();
        state.ResumeTiming();
    }
}

}  // namespace

BENCHMARK(BM_LoadTake)
    ->ArgsProduct({{1000, 2000, 4000}, {0, 1}})
    ->ArgNames({"n", "again"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_InsertRemove)->Arg(1000)->Arg(4000)->Arg(16000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_InsertRemoveBeside)
    ->ArgsProduct({{1000, 4000, 16000}, {0, 1, 2}})
    ->ArgNames({"n", "beside"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LocalAddRemove)->Arg(1000)->Arg(4000)->Arg(16000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WithdrawPose)->Arg(1000)->Arg(4000)->Arg(16000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WithdrawOrPose)
    ->ArgsProduct({{1000, 4000, 16000}, {0, 1}})
    ->ArgNames({"n", "posed"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WithdrawOrPoseShortChannel)
    ->ArgsProduct({{1000, 4000, 16000}, {0, 1}})
    ->ArgNames({"n", "posed"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WithdrawOrPoseWindow)
    ->ArgsProduct({{1000, 4000, 16000}, {0, 1}})
    ->ArgNames({"n", "posed"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WithdrawPoseAll)->Arg(1000)->Arg(4000)->Arg(16000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WithdrawOrPoseAll)
    ->ArgsProduct({{1000, 4000, 16000}, {0, 1}})
    ->ArgNames({"n", "posed"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ManyCycles)->Arg(1000)->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
