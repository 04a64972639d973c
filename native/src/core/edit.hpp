// Change_Animation (paper 3.5): the user sets some variables; blocking variables keep their
// values; the free ones are repaired with the best acceptable solution, closest to the last
// good animation; or there is no acceptable repair and nothing changes.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/conflict.hpp"
#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/propagator.hpp"
#include "core/solver.hpp"

namespace mien {

struct BlockingPolicy {
    uint32_t flags = 1;    // MIEN_BLOCK_* from mien.h
    double window = 24.0;  // frames, for MIEN_BLOCK_LOCAL
};

enum class VarStatus : uint8_t { Set = 0, Blocking = 1, Frozen = 2, Free = 3 };

struct Band {
    Interval time, value;
};

// How exact the grabbed keys' bands are: as propagation leaves them, or with their ends shaved
// (probed by bisection: what a person dragging sees; a few dozen propagations more at the grab).
enum class Bands : uint8_t { Propagated, Shaved };

struct CpChange {
    CpId cp;
    double time, value;
};

struct CpStatus {
    CpId cp;
    VarStatus time, value;
};
struct ExactSearch;  // exactness.hpp

// A pending change. The model is untouched until commit().
class Edit {
public:
    // Grab CPs: find the free variables under the policy, propagate the blocking ones, and
    // compute each grabbed CP's band. Throws Error(INVALID_ARGUMENT / NOT_FOUND) on bad CPs.
    // If the blocking variables leave no room at all (the animation around the CPs already
    // violates requirements), grab_ok() is false and conflict() explains.
    Edit(Model& model, std::vector<CpId> grabbed, BlockingPolicy policy, Bands bands = Bands::Propagated);
    bool grab_ok() const { return grab_ok_; }

    const std::vector<CpId>& grabbed() const { return grabbed_; }
    const std::vector<Band>& bands() const { return bands_; }

    // Set grabbed CPs to these positions (NaN keeps a coordinate) and repair from the state
    // before the drag. With stop_at_boundary, an unreachable target is approached along the
    // straight line from the start as far as a repair exists. Returns false (edit keeps its
    // previous result) when no repair exists; conflict() then explains.
    bool update(std::span<const double> times, std::span<const double> values, bool stop_at_boundary,
                double* reached);

    // Repair with the grabbed CPs free too (after a deletion next to them): nothing is set.
    bool repair_all_free();

    std::vector<CpChange> changes() const;
    std::vector<CpStatus> statuses() const;
    void commit();
    const Conflict& conflict() const { return conflict_; }
    bool has_result() const { return has_result_; }

    // An edit holding a solution computed elsewhere: values per variable, and (sorted) the
    // unchanged ones that go onto their grid point; without those, they are worked out, and if
    // the values cannot hold exactly the edit has no result (conflict() says why).
    static std::unique_ptr<Edit> from_assignment(Model& model, std::vector<std::pair<VarId, int64_t>> values,
                                                 std::optional<std::vector<VarId>> to_grid = std::nullopt);

private:
    enum class Outcome : uint8_t {
        Repaired,  // result_ holds the repair
        NoRepair,  // none on the grid (explain() says why)
        Inexact,   // none that holds exactly next to a blocking key's exact value (conflict_ says)
    };

    explicit Edit(Model& model);
    void collect_free(BlockingPolicy policy);
    // MIEN_BLOCK_KEEP_VIOLATIONS: constraints over free variables and none of the set ones
    // that the animation already breaks take no part in this edit's propagation and search.
    void leave_out_violated();
    void shave_bands();
    Outcome try_positions(const std::vector<int64_t>& times, const std::vector<int64_t>& values);
    Outcome search_from(const std::vector<int64_t>& times, const std::vector<int64_t>& values, bool keep_free_times);
    void explain(const std::vector<int64_t>& times, const std::vector<int64_t>& values, bool at_grab);
    bool is_set(VarId v) const;
    bool moves(VarId v, int64_t value) const;  // does the result's `value` for v change v?
    Outcome adopt_search(ExactSearch&& found);  // a search's result becomes the edit's, or not

    Model& model_;
    std::vector<CpId> grabbed_;
    BlockingPolicy policy_;
    std::vector<VarId> free_vars_;       // free variables (not set, not blocked), importance order
    std::vector<VarId> set_vars_;        // the grabbed CPs' variables, not blocked by the policy
    std::vector<int64_t> preferred_;     // current grid values of free_vars_
    DomainStore store_;
    Propagator propagator_;
    size_t base_mark_ = 0;
    std::vector<Band> bands_;
    std::vector<std::pair<VarId, int64_t>> result_;  // var -> new grid index
    std::vector<VarId> to_grid_;                     // sorted: onto the grid point though unchanged
                                                     // (see make_exact in exactness.hpp)
    std::vector<VarId> frozen_;
    std::unordered_set<ConstraintId> left_out_;  // see leave_out_violated()
    bool has_result_ = false;
    bool grab_ok_ = true;
    bool search_gave_up_ = false;  // the last repair search ran out of budget
    bool has_free_times_ = false;  // some free variable is a time
    Conflict conflict_;
};

// After CPs were inserted or constraints added, make the animation good again around them:
// the given CPs keep their positions (set), the rest is repaired under the policy and written
// into the model. Throws Error(MIEN_ERROR_CONFLICT) with `conflict` filled in when no repair
// exists (the caller rolls the model back).
void settle(Model& model, const std::vector<CpId>& set_cps, BlockingPolicy policy, Conflict& conflict);
// The same with the given CPs free as well: used after deleting a CP, around its neighbours.
void settle_around(Model& model, const std::vector<CpId>& cps, BlockingPolicy policy, Conflict& conflict);

}  // namespace mien
