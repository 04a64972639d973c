#include "lipsync/plan.hpp"

#include <cmath>
#include <deque>

#include <fmt/format.h>

#include "core/error.hpp"

namespace mien::lipsync {

namespace {

double on_grid_up(double frames, double step) { return std::ceil(frames / step - 1e-9) * step; }
double on_grid_down(double frames, double step) { return std::floor(frames / step + 1e-9) * step; }
double on_grid(double frames, double step) { return std::round(frames / step) * step; }

}  // namespace

Plan plan_cues(const Track& track, const Mapping& mapping, double fps, double start_frame, double time_step) {
    if (!(fps > 0) || !(time_step > 0)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the frame rate and time step must be more than 0");
    const Timing& timing = mapping.timing;
    Plan plan;
    plan.hold_frames = on_grid_up(timing.min_hold * fps, time_step);
    const double tol = timing.tolerance * fps;
    std::deque<double> last_second;  // targets of the changes kept in the last second
    for (size_t i = 0; i < track.cues.size(); ++i) {
        const Cue& cue = track.cues[i];
        const ShapeMapping* m = mapping.find(track.shapes, cue.shape);
        if (!m)
            fail(MIEN_ERROR_NOT_FOUND,
                 fmt::format("{}:{}: the mapping {} has no entry for the {} shape '{}'", track.origin, cue.line,
                             mapping.origin, to_string(track.shapes), cue.shape));
        PlannedCue p;
        p.cue = i;
        p.mapping = m;
        p.start = start_frame + cue.start * fps;
        p.end = start_frame + cue.end * fps;
        // Consecutive cues of one shape are one cue (Papagayo repeats a phoneme across words).
        while (i + 1 < track.cues.size() && track.cues[i + 1].shape == cue.shape &&
               std::abs(track.cues[i + 1].start - track.cues[i].end) < 1e-9) {
            ++i;
            p.end = start_frame + track.cues[i].end * fps;
        }
        p.window_lo = on_grid_up(p.start - tol, time_step);
        p.window_hi = on_grid_down(p.end + tol, time_step);
        if (m->expression.empty()) {
            p.target = on_grid((p.start + p.end) / 2, time_step);
            plan.rests.push_back(p);
            continue;
        }
        double target = on_grid((p.start + p.end) / 2, time_step);
        if (!plan.kept.empty()) target = std::max(target, plan.kept.back().target + plan.hold_frames);
        target = std::max(target, p.window_lo);
        if (target > p.window_hi) {
            const PlannedCue& before = plan.kept.back();
            plan.dropped.push_back({p.cue, fmt::format("within the minimum hold ({:.0f} ms) of the cue of line {}",
                                                       timing.min_hold * 1000, track.cues[before.cue].line)});
            continue;
        }
        while (!last_second.empty() && target - last_second.front() >= fps) last_second.pop_front();
        if (static_cast<double>(last_second.size()) + 1 > timing.max_rate) {
            plan.dropped.push_back({p.cue, fmt::format("more than {:g} mouth-shape changes in one second", timing.max_rate)});
            continue;
        }
        p.target = target;
        last_second.push_back(target);
        plan.kept.push_back(p);
    }
    return plan;
}

}  // namespace mien::lipsync
