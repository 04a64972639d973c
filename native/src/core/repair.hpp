// Repair (paper 3.5) and what surrounds it, one concept per header: a pending edit and its
// repair (edit.hpp), why there is none (conflict.hpp), the whole take solved at once
// (solve_model.hpp) and where a new CP may go (insertion_region.hpp).
#pragma once

#include "core/conflict.hpp"
#include "core/edit.hpp"
#include "core/insertion_region.hpp"
#include "core/solve_model.hpp"
