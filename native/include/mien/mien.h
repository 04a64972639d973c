/*
 * mien.h - the C ABI of libmien, Mien's constraint engine for facial animation.
 *
 * This header is the library's only door. It follows the design of Zs. Ruttkay,
 * "Constraint-based facial animation" (CWI INS-R9907, 1999): keyframes are control
 * points (CPs) whose time and value are variables, requirements become numerical
 * constraints, interval propagation gives every variable its feasible interval, and
 * edits are repaired within the freedom that blocking variables leave.
 *
 * Conventions
 * - Every function that can fail returns a mien_status. On failure nothing was
 *   changed, and mien_last_error() returns a message saying what was wrong.
 * - No exception, assert or abort crosses this boundary.
 * - Times are in frames (doubles); values are in the channel's own units.
 * - Bulk data travels as arrays: all CPs of a channel in one call.
 * - Strings returned as `const char **out` are owned by the model and stay valid
 *   until the next call on the same model (copy them if you keep them).
 * - A model is not thread-safe; different models may be used from different threads.
 */
#ifndef MIEN_H
#define MIEN_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define MIEN_API __declspec(dllexport)
#else
#define MIEN_API __attribute__((visibility("default")))
#endif

/* Bumped whenever a declaration in this header changes meaning. */
#define MIEN_ABI_VERSION 1

typedef enum mien_status {
    MIEN_OK = 0,
    MIEN_ERROR_INVALID_ARGUMENT = 1, /* NaN/inf, null pointer, bad index, reversed interval, ... */
    MIEN_ERROR_NOT_FOUND = 2,        /* unknown channel, CP, requirement, set, expression or action */
    MIEN_ERROR_CONFLICT = 3,         /* no acceptable repair / no solution; see mien_conflict_json */
    MIEN_ERROR_GAVE_UP = 4,          /* the search budget ran out before a solution was found or ruled out */
    MIEN_ERROR_PARSE = 5,            /* a requirement or expression file is malformed (file:line:column) */
    MIEN_ERROR_IO = 6,               /* a file could not be read */
    MIEN_ERROR_BUFFER_TOO_SMALL = 7, /* the caller's array is shorter than the data */
    MIEN_ERROR_INTERNAL = 99         /* a bug in libmien; the model is unchanged */
} mien_status;

typedef struct mien_model mien_model; /* channels, CPs, requirements, constraints */
typedef struct mien_edit mien_edit;   /* a pending change: a drag, a repair, a solution */

typedef int64_t mien_cp_id;     /* stable for the life of a CP; never reused in a model */
typedef int32_t mien_channel_id; /* index in creation order */
typedef int64_t mien_requirement_id;

/* ---- library --------------------------------------------------------------------- */

MIEN_API uint32_t mien_abi_version(void);
MIEN_API const char *mien_version_string(void);
/* Message of the last failed call in this thread ("" if none). */
MIEN_API const char *mien_last_error(void);

/* ---- model ------------------------------------------------------------------------ */

typedef struct mien_model_options {
    double time_step;  /* time grid in frames (default 1; 0.1 gives a sub-frame grid) */
    double value_step; /* value grid (default 1e-4). Changed values go onto the grid; a key
                          left in place keeps its exact value, and every result (drag, change,
                          solution) meets the constraints with those exact values, not only on
                          the grid, or is refused with MIEN_ERROR_CONFLICT */
    double time_min;   /* domain of every time variable, frames (default -1e6) */
    double time_max;   /* (default 1e6) */
    double fps;        /* frame rate used to convert seconds in requirement files (default 30) */
    int64_t search_budget; /* node limit for backtracking search (default 200000) */
} mien_model_options;

MIEN_API void mien_model_options_default(mien_model_options *options);
MIEN_API mien_status mien_model_create(const mien_model_options *options, mien_model **out);
MIEN_API void mien_model_destroy(mien_model *model);

/* The large blocks of destroyed models' arrays (constraints, variables, control points) are
 * kept, up to 256 MB in all, for the models created after them: loading a take again then
 * needs no fresh pages from the system, each a page fault on first touch. mien_memory_kept
 * gives the bytes kept now, mien_memory_release frees them. Nothing is kept in builds with
 * AddressSanitizer. */
MIEN_API int64_t mien_memory_kept(void);
MIEN_API void mien_memory_release(void);

/* ---- channels and control points ---------------------------------------------------- */

/* A channel is one animated parameter (a shape key), with its value domain and neutral value. */
MIEN_API mien_status mien_channel_add(mien_model *model, const char *name, double value_min,
                                      double value_max, double neutral, mien_channel_id *out);
MIEN_API mien_status mien_channel_count(const mien_model *model, int32_t *out);
MIEN_API mien_status mien_channel_find(const mien_model *model, const char *name, mien_channel_id *out);
MIEN_API mien_status mien_channel_name(const mien_model *model, mien_channel_id channel, const char **out);
MIEN_API mien_status mien_channel_cp_count(const mien_model *model, mien_channel_id channel, int32_t *out);

/* All CPs of a channel ordered by time. Any of ids/times/values may be NULL. */
MIEN_API mien_status mien_channel_get_cps(const mien_model *model, mien_channel_id channel,
                                          mien_cp_id *ids, double *times, double *values,
                                          int32_t capacity);

/* Replace all CPs of a channel (loading a take or a scene). Times must be strictly increasing
 * and finite. No constraint is enforced: use mien_check_json to see violations. Templates
 * (general and channel requirements) are re-expanded over the new CPs. */
MIEN_API mien_status mien_channel_set_cps(mien_model *model, mien_channel_id channel,
                                          const double *times, const double *values, int32_t n,
                                          mien_cp_id *out_ids /* n, may be NULL */);

/* Replace all CPs of several channels at once, from keys laid out as Blender stores them:
 * keys[i] holds 2 * counts[i] floats, the frame and value of each key of channels[i], in
 * strictly increasing time. The same as mien_channel_set_cps on each channel, as one change:
 * on an error (the message names the channel and the key) no channel is changed. Channel i's
 * keys get consecutive ids in time order from out_first_ids[i] (-1 for a channel given no key;
 * n_channels entries, may be NULL). A channel may appear once. */
MIEN_API mien_status mien_channels_set_keys(mien_model *model, int32_t n_channels,
                                            const mien_channel_id *channels,
                                            const float *const *keys, const int32_t *counts,
                                            mien_cp_id *out_first_ids);

MIEN_API mien_status mien_cp_channel(const mien_model *model, mien_cp_id cp, mien_channel_id *out);
MIEN_API mien_status mien_cp_get(const mien_model *model, mien_cp_id cp, double *time, double *value);

/* The requirements binding CPs (paper 3.6: the constraints referring to a CP): the ids of the
 * posed requirements with a constraint over any of the `n` CPs, ascending, each once; with
 * MIEN_BINDING_VIOLATED only those with such a constraint broken by the current animation.
 * *out_n gets the count; `out` (capacity entries, may be NULL to ask the count) the ids.
 * MIEN_ERROR_NOT_FOUND for an id that is no CP. */
enum { MIEN_BINDING_ANY = 0, MIEN_BINDING_VIOLATED = 1 };
MIEN_API mien_status mien_cp_requirements(const mien_model *model, const mien_cp_id *cps, int32_t n,
                                          int32_t which, mien_requirement_id *out, int32_t capacity,
                                          int32_t *out_n);

/* ---- feasible intervals --------------------------------------------------------------- */

/* Full propagation from scratch (Reduce_Domains over all constraints): afterwards every
 * variable holds its feasible interval. MIEN_ERROR_CONFLICT if some domain became empty. */
MIEN_API mien_status mien_model_propagate(mien_model *model);

/* Feasible intervals of a channel's CPs from the last propagation (kept up to date
 * incrementally as constraints and CPs change). Any pointer may be NULL. */
MIEN_API mien_status mien_channel_get_feasible(const mien_model *model, mien_channel_id channel,
                                               double *time_min, double *time_max,
                                               double *value_min, double *value_max,
                                               int32_t capacity);

/* ---- blocking policies and edits ------------------------------------------------------- */

/* Flags; combine with |. A CP is blocked (both its variables keep their values) if any
 * CP-blocking rule applies; KEEP_TIMING/KEEP_VALUES block one kind of variable everywhere. */
enum {
    MIEN_BLOCK_LOCAL = 1u << 0,         /* CPs further than `window` frames from every set CP */
    MIEN_BLOCK_LEFT_TO_RIGHT = 1u << 1, /* CPs before the earliest set CP */
    MIEN_BLOCK_KEEP_TIMING = 1u << 2,   /* every time variable that is not set */
    MIEN_BLOCK_KEEP_VALUES = 1u << 3,   /* every value variable that is not set */
    /* Not a blocking rule: the edit repairs what it breaks, not what was broken before it.
     * Constraints over none of the set CPs that the animation violates when the edit begins
     * are left out of its repair (and keep their violation; mien_cp_requirements lists them). */
    MIEN_BLOCK_KEEP_VIOLATIONS = 1u << 4
};

typedef struct mien_blocking_policy {
    uint32_t flags;
    double window; /* frames, for MIEN_BLOCK_LOCAL */
} mien_blocking_policy;

/* Variable status, for colouring CPs (paper 3.5-3.6). */
enum { MIEN_VAR_SET = 0, MIEN_VAR_BLOCKING = 1, MIEN_VAR_FROZEN = 2, MIEN_VAR_FREE = 3 };

/* Grab CPs (Change_Animation, 3.5): identifies blocking variables, propagates their values and
 * yields the interval each grabbed CP may be dragged to. The model is not changed until
 * mien_edit_commit. */
MIEN_API mien_status mien_drag_begin(mien_model *model, const mien_cp_id *cps, int32_t n,
                                     const mien_blocking_policy *policy, mien_edit **out);

/* Per grabbed CP (in the order given to mien_drag_begin): the feasible time and value band. */
MIEN_API mien_status mien_drag_feasible(const mien_edit *edit, double *time_min, double *time_max,
                                        double *value_min, double *value_max, int32_t capacity);

enum {
    MIEN_DRAG_STOP_AT_BOUNDARY = 1u << 0 /* if the CPs together have no repair where they were
                                            put (each is always clamped to its own band first,
                                            mien_drag_feasible), go as far as possible along the
                                            straight line from the start */
};

/* Move the grabbed CPs to the given positions and repair the rest, always starting from the
 * good state before the drag (so the result depends only on where the keys are). Each grabbed
 * CP is first clamped to its own band (mien_drag_feasible), with or without the flag. On success
 * the edit holds a repaired animation and *out_reached (may be NULL) tells how far along the
 * move it got (1 = all the way). MIEN_ERROR_CONFLICT leaves the edit at its previous result. */
MIEN_API mien_status mien_drag_update(mien_edit *edit, const double *times, const double *values,
                                      int32_t n, uint32_t flags, double *out_reached);

/* Statuses of the variables the edit touched: every CP not listed is blocking. */
MIEN_API mien_status mien_edit_status_count(const mien_edit *edit, int32_t *out);
MIEN_API mien_status mien_edit_status(const mien_edit *edit, mien_cp_id *cps, int32_t *time_status,
                                      int32_t *value_status, int32_t capacity);

/* The CPs whose time or value differ from the model (the result of the edit). */
MIEN_API mien_status mien_edit_change_count(const mien_edit *edit, int32_t *out);
MIEN_API mien_status mien_edit_changes(const mien_edit *edit, mien_cp_id *cps, double *times,
                                       double *values, int32_t capacity);

/* Write the edit's result into the model and destroy the edit. */
MIEN_API mien_status mien_edit_commit(mien_edit *edit);
/* Destroy an edit without changing the model. NULL is allowed. */
MIEN_API void mien_edit_cancel(mien_edit *edit);

/* One-shot change: set these CPs to these times/values and repair (begin + update + commit).
 * As in a drag, each set CP is first clamped to its own feasible band (mien_drag_feasible), so
 * a typed value beyond the band lands on its edge (a few grid steps inside it where a blocking
 * key's exact value, between grid points, puts the exact edge there). On MIEN_ERROR_CONFLICT (no repair even
 * there) the model is exactly as before. */
MIEN_API mien_status mien_change(mien_model *model, const mien_cp_id *cps, const double *times,
                                 const double *values, int32_t n, const mien_blocking_policy *policy);

/* Insert a CP (paper 3.5, Figure 5): template requirements gain constraints on it, the new CP
 * is clamped to its feasible band (as mien_change does), other CPs are repaired under the
 * policy, or MIEN_ERROR_CONFLICT and nothing changes. Requirements that
 * pair channels may insert partner CPs too: re-read the channels listed by
 * mien_model_changed_channels. */
MIEN_API mien_status mien_cp_insert(mien_model *model, mien_channel_id channel, double time,
                                    double value, const mien_blocking_policy *policy, mien_cp_id *out);
MIEN_API mien_status mien_cp_remove(mien_model *model, mien_cp_id cp, const mien_blocking_policy *policy);

/* Channels whose CPs were added, removed or moved by the last successful model-changing call. */
MIEN_API mien_status mien_model_changed_channels(const mien_model *model, mien_channel_id *out,
                                                 int32_t capacity, int32_t *out_n);

/* Where a new CP may be inserted in a channel between t_from and t_to (paper Figure 8), with all
 * other CPs blocked: for each free time grid point, the value interval (vmin > vmax where none).
 * The interval propagation gives after inserting there; in a few cases with a symmetric
 * partner, a superset of it (core/insertion_region.hpp says which). The model is not changed. */
MIEN_API mien_status mien_insertion_region(mien_model *model, mien_channel_id channel, double t_from,
                                           double t_to, double *times, double *value_min,
                                           double *value_max, int32_t capacity, int32_t *out_n);

/* ---- solutions ------------------------------------------------------------------------- */

enum {
    MIEN_CHOICE_DEFAULT = 0, /* deterministic: each variable's preferred value, in time order */
    MIEN_CHOICE_RANDOM = 1,  /* seeded: a seed reproduces the solution */
    MIEN_CHOICE_BEST = 2     /* closest to the current animation, most important variables first */
};

/* Find_Solution (3.3) over the whole model, as a pending edit: dry-run it with
 * mien_edit_changes, apply with mien_edit_commit. */
MIEN_API mien_status mien_solve(mien_model *model, int32_t choice, uint64_t seed, mien_edit **out);

/* The same with part of the animation kept as it is (a Repair under a blocking policy):
 * MIEN_BLOCK_KEEP_TIMING keeps every time, MIEN_BLOCK_KEEP_VALUES every value,
 * MIEN_BLOCK_LEFT_TO_RIGHT every CP before `from_time` (frames), and the `n_kept` CPs listed in
 * `kept` (may be NULL when 0) keep both. MIEN_BLOCK_LOCAL is measured from set CPs, which a
 * solution has none of: MIEN_ERROR_INVALID_ARGUMENT. MIEN_ERROR_CONFLICT (with
 * mien_conflict_json) when no solution leaves the kept variables where they are. */
MIEN_API mien_status mien_solve_keeping(mien_model *model, int32_t choice, uint64_t seed,
                                        uint32_t keep_flags, double from_time,
                                        const mien_cp_id *kept, int32_t n_kept, mien_edit **out);

/* JSON describing the last conflict on this model: {"message", "reason", "requirements":
 * [names...], "requirement_ids", "details":[{"id", "name", "set", "source", "origin", "line",
 * "keys":[{"cp", "channel", "time", "value"}...]}...], "cps":[ids...], "involves_change"}:
 * a minimal set of requirements that cannot hold together with the change, each with the keys
 * of the problem it binds. "reason": "no_repair" (none within the blocking policy's freedom),
 * "search_budget" (the search ran out of budget; a repair may exist, so "requirements" may be
 * empty), "inexact" (none holds exactly next to a protected value between grid points),
 * "already_violated" (the keys that must stay break requirements before any move),
 * "no_solution" (mien_solve and the settling after an insertion). */
MIEN_API mien_status mien_conflict_json(const mien_model *model, const char **out);

/* ---- requirements (paper 2.3) -------------------------------------------------------- */

/* Load a requirement file (TOML). All its requirements are posed. Channel names are resolved
 * through the rig mapping. Errors name file:line:column and nothing is applied. Loading a set
 * that the current animation violates is not an error: see mien_check_json. */
MIEN_API mien_status mien_requirements_load_file(mien_model *model, const char *path);
/* Same from text; `origin` names the text in messages (e.g. a Blender text block). */
MIEN_API mien_status mien_requirements_load_string(mien_model *model, const char *text, const char *origin);

/* Pose (1) or withdraw (0) a whole set, every requirement of a source, or one requirement.
 * Posing re-adds exactly the constraints the set had. */
MIEN_API mien_status mien_set_posed(mien_model *model, const char *set_name, int32_t posed);
MIEN_API mien_status mien_source_posed(mien_model *model, const char *source, int32_t posed);
MIEN_API mien_status mien_requirement_posed(mien_model *model, mien_requirement_id id, int32_t posed);
MIEN_API mien_status mien_requirement_remove(mien_model *model, mien_requirement_id id);

/* JSON: {"requirements":[{"id","name","set","source","scope","posed","origin","line",
 * "constraints"}...], "sets":[...], "sources":[...]} */
MIEN_API mien_status mien_requirements_json(const mien_model *model, const char **out);

/* Rig mapping: explicit table entries "arkitName = shapeKeyName" take precedence over the
 * built-in spellings (eyeBlinkLeft, eyeBlink_L, EyeBlinkLeft, eyeBlink.L, ...). */
MIEN_API mien_status mien_rig_map(mien_model *model, const char *canonical_name, const char *channel_name);

/* Local (one-time) constraints on chosen CPs, as the add-on makes them from a selection. */
enum {
    MIEN_LOCAL_TIME_RANGE = 0,   /* 1 CP: t in [lo,hi] */
    MIEN_LOCAL_VALUE_RANGE = 1,  /* 1 CP: v in [lo,hi] */
    MIEN_LOCAL_TIME_DIFF = 2,    /* 2 CPs: t1 - t0 in [lo,hi] */
    MIEN_LOCAL_VALUE_DIFF = 3,   /* 2 CPs: v1 - v0 in [lo,hi] */
    MIEN_LOCAL_VALUE_RATIO = 4,  /* 2 CPs: v1 / v0 in [lo,hi] */
    MIEN_LOCAL_DURATION_RATIO = 5, /* 4 CPs: (t1 - t0) / (t3 - t2) in [lo,hi] */
    MIEN_LOCAL_SPEED = 6,        /* 2 CPs: (v1 - v0) / (t1 - t0) in [lo,hi], per frame */
    MIEN_LOCAL_SAME_TIME = 7     /* n CPs: all at the same time */
};
/* Adds the constraint as a requirement of source "animator", set "local"; the current
 * animation is repaired under the policy (level I change, 3.5) or MIEN_ERROR_CONFLICT. */
MIEN_API mien_status mien_local_add(mien_model *model, const char *name, int32_t kind,
                                    const mien_cp_id *cps, int32_t n, double lo, double hi,
                                    const mien_blocking_policy *policy, mien_requirement_id *out);

/* ---- expressions (paper 2.2, 3.4) ----------------------------------------------------- */

/* Load every *.toml in a folder, or one file, into the model's expression library. */
MIEN_API mien_status mien_expressions_load(mien_model *model, const char *path);
/* JSON: {"expressions":[{"name","description","channels":[...],"snapshot":bool,
 * "duration":[min,max] (frames)}...]} */
MIEN_API mien_status mien_expressions_json(const mien_model *model, const char **out);

/* Insert an expression action starting at `start` frames: its CPs go into the mapped channels and
 * its constraints stay posed on them (scope "expression"). choice is MIEN_CHOICE_DEFAULT or
 * MIEN_CHOICE_RANDOM (seeded); intensity scales values between neutral and the expression's
 * own. Existing CPs are repaired under the policy, or MIEN_ERROR_CONFLICT and nothing changes. */
MIEN_API mien_status mien_expression_insert(mien_model *model, const char *expression, double start,
                                            int32_t choice, uint64_t seed, double intensity,
                                            const mien_blocking_policy *policy, int64_t *out_action);
MIEN_API mien_status mien_action_remove(mien_model *model, int64_t action);
/* JSON: {"actions":[{"id","expression","start","cps":[ids]}...]} */
MIEN_API mien_status mien_actions_json(const mien_model *model, const char **out);

/* ---- checking ------------------------------------------------------------------------ */

/* Every violated posed constraint under the current animation (actual values, not the grid):
 * {"violations":[{"kind","requirement","source","set","scope","constraint","channels":[...],
 * "frames":[...],"cps":[...],"measured","allowed":[lo,hi],"origin","line"}...],
 * "checked": n, "keys": k, "samples": s}
 * kind is "constraint" (a posed constraint at the keys), "slider_range" (a key outside its
 * channel's [value_min, value_max], reported without any requirement: Blender clamps it) or
 * "between_keys" (a sample from mien_check_samples; frames = [peak time], measured = peak,
 * extra "between":[t_left,t_right]). Sorted by first frame, then requirement, then channel.
 * Infinite bounds and undefined values are null. Consumes the samples sent before. */
MIEN_API mien_status mien_check_json(mien_model *model, const char **out);

/* Check sampled curve values between keys (Bezier overshoot): value-range requirements are
 * evaluated at each sample. Adds records with "kind":"between_keys" to the next check.
 * Times strictly increasing; a call replaces the channel's samples (n = 0 removes them). */
MIEN_API mien_status mien_check_samples(mien_model *model, mien_channel_id channel,
                                        const double *times, const double *values, int32_t n);

/* Keyframe interpolation of the segment that starts at a key, in Blender's
 * Keyframe.interpolation order. Values above MIEN_INTERP_BEZIER are Blender's easing modes
 * (SINE ... ELASTIC): the library does not evaluate them; the host sends their values as
 * samples (mien_check_curve.samples). */
#define MIEN_INTERP_CONSTANT 0
#define MIEN_INTERP_LINEAR 1
#define MIEN_INTERP_BEZIER 2

/* One channel's F-curve as the host stores it, n keys (the channel's CPs, in time order):
 *   co            2n doubles: frame, value of each key (as given to mien_channel_set_cps)
 *   handle_left   2n doubles: frame, value of each key's left handle; may be null when no
 *   handle_right  2n doubles  segment is Bezier
 *   interpolation n values, MIEN_INTERP_*, of the segment from key i to key i + 1 (the last
 *                 one is not used); null: no segment is evaluated by the library (a curve
 *                 whose F-modifiers change it: send all of its values as samples)
 *   samples       2m doubles: frame, value pairs the host evaluated itself (easing segments,
 *                 F-modified curves), frames strictly increasing; m may be 0 (samples null). */
typedef struct mien_check_curve {
    mien_channel_id channel;
    int32_t n;
    const double *co;
    const double *handle_left;
    const double *handle_right;
    const int32_t *interpolation;
    int32_t m;
    const double *samples;
} mien_check_curve;

/* Between-key check from the curves themselves, all channels in one call: for each curve, the
 * exact extremes of every Bezier segment (evaluated as Blender 3.x-4.x evaluates them, handles
 * longer than their segment shortened as Blender does) merged with its samples become the
 * channel's between-key samples for the next mien_check_json, exactly as mien_check_samples
 * would set them (a curve with no Bezier extreme and no sample removes them). Every curve is
 * validated before anything changes; MIEN_ERROR_INVALID_ARGUMENT, naming the curve's index,
 * its channel and the key or sample, when: n differs from the channel's CP count, or a key
 * differs from its CP (the curve is not the one the CPs were set from); a number is NaN or
 * infinite; keys or sample frames are not strictly increasing; a pointer that is needed is
 * null; n or m is negative; an interpolation is negative; a Bezier segment's handle points
 * away from it (a right handle before its key, a left handle after it); a channel comes
 * twice. MIEN_ERROR_NOT_FOUND for an unknown channel. */
MIEN_API mien_status mien_check_curves(mien_model *model, const mien_check_curve *curves,
                                       int32_t count);

/* Checking mode (on = 1): requirements posed afterwards never insert CPs (paired templates do
 * not align channels), so a take is checked exactly as it was loaded. Off (0) is the default. */
MIEN_API mien_status mien_check_mode(mien_model *model, int32_t on);

/* ---- persistence ------------------------------------------------------------------------ */

/* Requirement texts, pose states, local constraints and expression actions as JSON, with CPs
 * named by (channel, time) so the state survives a reload of the animation. */
MIEN_API mien_status mien_state_json(const mien_model *model, const char **out);
/* Restore that state onto a model whose channels and CPs have been loaded. It moves no key;
 * requirements that pair channels (symmetry) may insert partner CPs: the channels it changed
 * are those of mien_model_changed_channels. */
MIEN_API mien_status mien_state_restore(mien_model *model, const char *json);

/* ---- lip-sync from speech timing tracks (paper 2.3, storyboard requirements) ---------- */

/* Tracks: Rhubarb Lip Sync's .tsv/.txt, .json and .xml, Papagayo's .pgo and .pg2, Moho switch
 * files .dat (frames, read at the model's frame rate), known by their extension. The mapping is
 * a TOML file (lipsync/default.toml, or a character's file with `base`) from mouth shapes to
 * viseme expressions and channel ranges. `start_frame` is the frame the track's 0 s falls on.
 * Errors in either file name file:line:column (MIEN_ERROR_PARSE); an unmapped shape is
 * MIEN_ERROR_NOT_FOUND naming the cue's line.
 *
 * JSON of the track as planned: {"origin", "set", "track", "format", "shapes", "sound",
 * "duration", "start_frame", "hold_frames", "notes":[...], "cues":[{"index", "start", "end",
 * "shape", "line", "frame_start", "frame_end", "status": "kept"|"rest"|"dropped"|"merged",
 * "target", "expression", "window":[lo, hi], "reason"}...]}. Changes nothing. */
MIEN_API mien_status mien_lipsync_read(mien_model *model, const char *track_path, const char *map_path,
                                       double start_frame, const char **out);
/* Insert a viseme action per kept cue and pose the track's requirements (source "storyboard",
 * set "lipsync <file name>", origin "lipsync:<track_path>"), solved with every key that was
 * there before held. An earlier insertion of the same track is replaced. choice and seed as
 * for mien_expression_insert (a seed gives a variant). Out (may be NULL): the JSON above with
 * "actions":[ids] and per kept cue "action" and "peak" (frame). MIEN_ERROR_CONFLICT (see
 * mien_conflict_json) when the visemes cannot meet the requirements; nothing changes then. */
MIEN_API mien_status mien_lipsync_insert(mien_model *model, const char *track_path, const char *map_path,
                                         double start_frame, int32_t choice, uint64_t seed,
                                         const char **out);
/* Remove an insertion as one: its actions and its requirements, by the origin it reported.
 * MIEN_ERROR_NOT_FOUND when no such track is loaded. */
MIEN_API mien_status mien_lipsync_remove(mien_model *model, const char *origin);
/* Check the current animation against a track: the JSON above with "checked":[{"index",
 * "shape", "line", "start", "end", "rest", "met", "at" (frame) | "reason"}...] (kept cues,
 * then pauses) and "missed": n. Changes nothing. */
MIEN_API mien_status mien_lipsync_check(mien_model *model, const char *track_path, const char *map_path,
                                        double start_frame, const char **out);
/* ---- selections: copy and paste, scaling, repetition (paper 3.6) ----------------------- */

/* The selected CPs (any channels; each once) as a clip, JSON text another model (another
 * Blender, a script) can paste: {"mien_clip":1, "fps", "channels":[{"name", "min", "neutral",
 * "max", "keys":[[frame, value]...]}...], "actions":[{"expression", "intensity", "choice",
 * "seed", "keys":[[channel, key]...]}...]}: per channel its profile (slider range and neutral)
 * and keys in time order; the expression actions lying wholly inside the selection, their CPs
 * as indices into the clip. */
MIEN_API mien_status mien_selection_copy(const mien_model *model, const mien_cp_id *cps, int32_t n,
                                         const char **out_json);

/* A channel's profile for copy and paste: what a loaded requirement file's [profile.<channel>]
 * sets (the file loaded last wins), the rest from its slider range and neutral. Any pointer may
 * be NULL. MIEN_ERROR_NOT_FOUND for a channel the model does not have. */
MIEN_API mien_status mien_channel_profile(const mien_model *model, mien_channel_id channel, double *min,
                                          double *neutral, double *max);

enum {
    MIEN_PASTE_OVERWRITE_RANGE = 1u << 0, /* remove each target channel's keys within the span of
                                             its pasted keys (otherwise only keys on their frames) */
    MIEN_PASTE_PAIR_IN_ORDER = 1u << 1,   /* pair with `targets` in order, whatever the names */
    MIEN_PASTE_PLAIN = 1u << 2            /* paste keys only, no expression actions */
};

typedef struct mien_paste_options {
    double start;    /* frame where the clip's first key lands */
    double duration; /* frames from the first to the last key; 0 keeps the clip's (times are
                        converted from the clip's fps to the model's) */
    uint32_t flags;  /* MIEN_PASTE_*; the default is MIEN_PASTE_OVERWRITE_RANGE */
    const mien_channel_id *targets; /* channels to pair with in order when names do not pair */
    int32_t n_targets;
    const char *profiles_json; /* may be NULL: {"source": {"clip channel": [min, neutral, max]},
                                  "target": {"model channel": [min, neutral, max]}} replace the
                                  clip's and the model's profiles */
} mien_paste_options;

MIEN_API void mien_paste_options_default(mien_paste_options *options);

/* Paste a clip. Channels pair by name through the rig map (eyeBlink_L to EyeBlinkLeft), or in
 * order with `targets` when a name does not resolve and the counts match; otherwise
 * MIEN_ERROR_NOT_FOUND listing both sides. Each value is mapped piecewise linearly so that the
 * source profile's min, neutral and max land on the target's. The clip's expression actions are
 * re-created on the pasted keys when the target has the expression, its channels are where the
 * keys land and the map is one stretch around an unchanged neutral (the intensity takes the
 * stretch); otherwise their keys are pasted plain ("dropped" says why). The posed requirements
 * hold afterwards: the pasted keys are kept as pasted and the rest repaired under the policy, or
 * the pasted keys move too within their requirements; or MIEN_ERROR_CONFLICT
 * (mien_conflict_json) and nothing changed. out_json (may be NULL): {"channels":[{"from", "to",
 * "channel", "cps"}...], "actions":[ids], "dropped":[reasons], "time_scale"}. */
MIEN_API mien_status mien_selection_paste(mien_model *model, const char *clip_json,
                                          const mien_paste_options *options,
                                          const mien_blocking_policy *policy, const char **out_json);

enum {
    MIEN_SCALE_VALUE_AROUND_NEUTRAL = 1u << 0, /* each key's value pivot is its channel's neutral */
    MIEN_SCALE_FIT = 1u << 1, /* only each channel's first and last selected keys go exactly to
                                 their scaled places; the keys between prefer theirs and are
                                 repaired with the rest (the selection's expression constraints
                                 decide how an onset stretches) */
    MIEN_SCALE_STOP_AT_BOUNDARY = 1u << 2 /* scale as far from 1 towards the factors as a repair
                                             exists */
};

typedef struct mien_scale {
    double time_factor, time_pivot;   /* t' = pivot + (t - pivot) * factor; factor > 0 */
    double value_factor, value_pivot; /* v' = pivot + (v - pivot) * factor */
    uint32_t flags;                   /* MIEN_SCALE_* */
} mien_scale;

/* Scale the selected CPs in time and value and repair the rest under the policy: every posed
 * requirement holds afterwards, or MIEN_ERROR_CONFLICT and nothing changed. *out_reached (may
 * be NULL): the fraction of the way from 1 to the factors that was made. */
MIEN_API mien_status mien_selection_scale(mien_model *model, const mien_cp_id *cps, int32_t n,
                                          const mien_scale *scale, const mien_blocking_policy *policy,
                                          double *out_reached);
/* The feasible factors, from 1 to the first boundary each way (the factors of `scale` are
 * ignored, its pivots and flags used): out_range = {time_lo, time_hi, value_lo, value_hi}, time
 * within [1/limit, limit], value within [0, limit]; a direction without room gives 1. The model
 * is not changed. */
MIEN_API mien_status mien_selection_scale_range(mien_model *model, const mien_cp_id *cps, int32_t n,
                                                const mien_scale *scale, const mien_blocking_policy *policy,
                                                double limit, double *out_range /* 4 */);

/* A live scale for an interactive operator: as mien_selection_scale with
 * MIEN_SCALE_STOP_AT_BOUNDARY, but every preview starts from the state before the first one (the
 * previous preview is taken back first), and the change stays open until
 * mien_selection_scale_preview_end keeps it (keep != 0) or takes it back exactly. Between the two
 * the model may be read; a failed preview leaves the model as before the first. */
MIEN_API mien_status mien_selection_scale_preview(mien_model *model, const mien_cp_id *cps, int32_t n,
                                                  const mien_scale *scale,
                                                  const mien_blocking_policy *policy,
                                                  double *out_reached);
MIEN_API mien_status mien_selection_scale_preview_end(mien_model *model, int32_t keep);

enum {
    MIEN_REPEAT_REPLACE_KEYS = 1u << 0 /* each occurrence replaces the keys of its channels within
                                          its span (a capture keyed on every frame); otherwise a
                                          key where an occurrence's key would go refuses it */
};

/* Insert an expression repeatedly: occurrences start at `from` and every interval after it
 * while they start before `to` (frames); the intervals are the middle of [min_interval,
 * max_interval] (MIEN_CHOICE_DEFAULT) or seeded random grid points in it (MIEN_CHOICE_RANDOM),
 * each occurrence an action of its own with its own seed. Consecutive occurrences' first keys
 * get a local time-difference requirement [min_interval, max_interval] ("<name> spacing #a-#b").
 * flags: MIEN_REPEAT_*; keys of another expression action in an occurrence's span refuse it.
 * All or nothing: MIEN_ERROR_CONFLICT names the occurrence. out_json (may be NULL):
 * {"actions":[ids], "spacing":[requirement ids], "starts":[frames]}. */
MIEN_API mien_status mien_expression_repeat(mien_model *model, const char *expression, double from,
                                            double to, double min_interval, double max_interval,
                                            int32_t choice, uint64_t seed, double intensity,
                                            uint32_t flags, const mien_blocking_policy *policy,
                                            const char **out_json);

#ifdef __cplusplus
}
#endif

#endif /* MIEN_H */
