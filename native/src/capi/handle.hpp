// The opaque handle behind mien_model* and mien_edit*, and the guard that keeps every
// exception inside the library.
#pragma once

#include <memory>
#include <new>
#include <string>

#include "core/error.hpp"
#include "core/feasibility.hpp"
#include "core/model.hpp"
#include "core/repair.hpp"
#include "mien/mien.h"

namespace mien {
struct RequirementsState;  // requirements/state.hpp: loaded texts, rig map, expressions, actions
struct CheckState;         // check/state.hpp: sampled curves for between-key checks

std::shared_ptr<RequirementsState> make_requirements_state();
std::shared_ptr<CheckState> make_check_state();
// Deep copies, for rolling back a failed call exactly.
std::shared_ptr<RequirementsState> copy_requirements_state(const RequirementsState&);

void set_last_error(const std::string& message);
void clear_last_error();
}  // namespace mien

struct mien_model {
    explicit mien_model(const mien::ModelOptions& options)
        : model(options),
          feasibility(model),
          requirements(mien::make_requirements_state()),
          check(mien::make_check_state()) {}
    mien_model(const mien_model&) = delete;
    mien_model& operator=(const mien_model&) = delete;

    mien::Model model;
    mien::Feasibility feasibility;  // refers to model
    mien::Conflict conflict;        // the last conflict
    std::string out;                // backing store of returned strings
    std::shared_ptr<mien::RequirementsState> requirements;
    std::shared_ptr<mien::CheckState> check;
    bool scale_preview = false;  // a mien_selection_scale_preview change is open
};

struct mien_edit {
    mien_model* owner = nullptr;
    std::unique_ptr<mien::Edit> edit;
};

namespace mien {

// Runs body; converts every exception to a status and message. The body returns a status.
template <typename Body>
mien_status guarded(Body&& body) noexcept {
    try {
        clear_last_error();
        return body();
    } catch (const Error& e) {
        set_last_error(e.what());
        return e.status();
    } catch (const std::bad_alloc&) {
        set_last_error("out of memory");
        return MIEN_ERROR_INTERNAL;
    } catch (const std::exception& e) {
        set_last_error(std::string("internal error: ") + e.what());
        return MIEN_ERROR_INTERNAL;
    } catch (...) {
        set_last_error("internal error: unknown exception");
        return MIEN_ERROR_INTERNAL;
    }
}

// Runs a mutation of the model; if it throws, the model (and requirement state) are restored
// to exactly what they were. The model takes itself back through its undo log, at the cost of
// what the call changed; the requirement state (loaded texts, the expression library, actions
// and local constraints, none of it per key) is copied.
template <typename Body>
mien_status transactional(mien_model* handle, Body&& body) noexcept {
    return guarded([&]() -> mien_status {
        if (!handle) fail(MIEN_ERROR_INVALID_ARGUMENT, "model is NULL");
        auto saved_requirements = copy_requirements_state(*handle->requirements);
        handle->model.begin_change();
        try {
            const mien_status status = body();
            handle->model.keep_change();
            return status;
        } catch (...) {
            handle->model.roll_back_change();
            handle->requirements = std::move(saved_requirements);
            throw;
        }
    });
}

}  // namespace mien

#define MIEN_REQUIRE(cond, msg) \
    do { if (!(cond)) ::mien::fail(MIEN_ERROR_INVALID_ARGUMENT, (msg)); } while (0)
