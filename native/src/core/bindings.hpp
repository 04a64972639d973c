// Which requirements bind which control points: what the editor lists for a key (paper 3.6,
// "by clicking on CPs, the constraints referring to the CP will be listed"), and what a repair
// that moved keys was keeping.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/model.hpp"

namespace mien {

enum class Binding : uint8_t {
    Any,       // every requirement with a constraint over one of the CPs
    Violated,  // only those with such a constraint broken by the CPs' current values
};

// The posed requirements binding any of `cps`, ascending, each once. The built-in key order is
// not a requirement and is never listed. Throws Error(NOT_FOUND) for an id that is no CP.
std::vector<RequirementId> requirements_binding(const Model& model, std::span<const CpId> cps, Binding which);

}  // namespace mien
