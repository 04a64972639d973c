// What a model change overwrote, so that a failed change can be taken back exactly without a
// copy of the model: the model records an inverse for every element it modifies that existed
// before the change began, and only the high-water marks of what it appended (appended
// elements are dropped as a whole). Rolling back replays the inverses newest first, so each
// one finds the model exactly as it left it.
//
// The inverses of the elementary changes a requirement makes once per key (a constraint added
// or removed, a variable's constraint list, a value assigned) are plain records that the model
// replays itself: a closure per entry cost a heap block for most of them, a third of the time
// of posing or withdrawing a requirement. Rarer changes keep a closure.
//
// Posing or withdrawing a requirement adds or removes its constraints one after another, in
// the order of their ids (up or down: the free list gives back the ids a withdrawal freed in
// reverse). Their records are runs: one record for consecutive ids that differ in nothing
// else, and for a removal the positions it held in its variables' lists, 4 bytes a constraint
// beside the records. Writing 32 bytes a constraint and list (160 for a speed limit) was most
// of the time of withdrawing a requirement on a long take.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "core/chunked_array.hpp"

namespace mien {

class Model;

class UndoLog {
public:
    using Inverse = std::function<void(Model&)>;

    // The elementary inverses; the model gives each its meaning (Model::undo_record). The
    // first three are runs (record_constraint): `count` constraints a, a + step, ...; the model
    // replays them one constraint at a time, newest first, each with count 1.
    enum class Op : uint8_t {
        Closure,           // closures_[a]
        AssignValue,       // variable a back to grid index `index` and exact value `exact`
        Unlink,            // constraint a leaves the lists of its slots' variables in mask b (it is last there)
        FreeReused,        // constraint a, added in a free slot: Unlink, then dead again with core flags `position`
        Reinstate,         // constraint a, removed, alive again and back in its slots' variables' lists at the
                           // positions packed in b (a byte per slot, kNotListed where it was not listed)
    };
    // A Reinstate slot whose list needs nothing; a list longer than this needs a closure.
    static constexpr uint32_t kNotListed = 0xFF;

    struct Record {
        Op op = Op::Closure;
        int8_t step = 0;  // a run: from one constraint to the next (+1 or -1; 0 while it holds one)
        uint32_t a = 0, b = 0;
        int32_t position = 0;
        int64_t index = 0;  // AssignValue: the grid index; a run: how many constraints it holds
        double exact = 0;
    };
    static_assert(sizeof(Record) == 32);

    // Where a change began.
    struct Mark {
        size_t records = 0, closures = 0, positions = 0;
    };

    UndoLog() = default;
    // A copy of a model is a new model: it starts with nothing to undo.
    UndoLog(const UndoLog&) {}
    UndoLog& operator=(const UndoLog&) {
        records_ = {};
        positions_ = {};
        closures_.clear();
        sealed_ = 0;
        return *this;
    }
    UndoLog(UndoLog&&) noexcept = default;
    UndoLog& operator=(UndoLog&&) noexcept = default;

    void record(const Record& r) { records_.push_back(r); }
    void record(Inverse inverse) {
        closures_.push_back(std::move(inverse));
        records_.push_back(Record{Op::Closure, 0, static_cast<uint32_t>(closures_.size() - 1)});
    }
    // The inverse of constraint `id` added (Unlink, FreeReused) or removed (Reinstate): it joins
    // the newest record when that is a run of the same op and b and position, of this change,
    // that `id` continues. For Reinstate, b is the constraint's own packed positions.
    void record_constraint(Op op, uint32_t id, uint32_t b, int32_t position) {
        if (op == Op::Reinstate) {
            positions_.push_back(b);
            b = 0;
        }
        if (records_.size() > sealed_ && extends_run(records_.back(), op, id, b, position)) return;
        start_run(op, id, b, position);
    }
    size_t record_count() const { return records_.size(); }
    // Where a change begins: what is recorded from now on never joins a run recorded before.
    Mark mark() {
        sealed_ = records_.size();
        return {records_.size(), closures_.size(), positions_.size()};
    }

    // Replays the inverses recorded after `mark`, newest first, and forgets them: closures are
    // called, the other records go to replay(record), runs one constraint at a time.
    template <class Replay>
    void undo_to(Mark mark, Model& model, Replay&& replay) {
        while (records_.size() > mark.records) {
            const Record r = records_.back();
            records_.pop_back();
            if (r.op == Op::Closure) {
                Inverse inverse = std::move(closures_.back());
                closures_.pop_back();
                inverse(model);
                continue;
            }
            if (!is_run(r.op)) {
                replay(r);
                continue;
            }
            Record one = r;
            one.index = 1;
            for (int64_t i = r.index - 1; i >= 0; --i) {
                one.a = static_cast<uint32_t>(r.a + r.step * i);
                if (r.op == Op::Reinstate) {
                    one.b = positions_.back();
                    positions_.pop_back();
                }
                replay(one);
            }
        }
        records_.truncate(records_.size(), kKeptBlocks);
        positions_.truncate(positions_.size(), kKeptBlocks);
    }
    // Forgets the inverses recorded after `mark` (the change succeeded). A log that grew
    // large for one big change gives its memory back, all but a few blocks that the next
    // change would otherwise map afresh.
    void drop_to(Mark mark) {
        records_.truncate(mark.records, kKeptBlocks);
        positions_.truncate(mark.positions, kKeptBlocks);
        closures_.resize(mark.closures);
        if (mark.closures == 0 && closures_.capacity() > kKeptClosures) std::vector<Inverse>().swap(closures_);
    }

private:
    static constexpr size_t kKeptClosures = 4096;
    // Blocks kept allocated across changes, per array: 1 MB each.
    static constexpr size_t kKeptBlocks = 32;

    [[gnu::noinline]] void start_run(Op op, uint32_t id, uint32_t b, int32_t position) {
        try {
            records_.push_back(Record{.op = op, .a = id, .b = b, .position = position, .index = 1});
        } catch (...) {
            if (op == Op::Reinstate) positions_.pop_back();
            throw;
        }
    }
    static bool is_run(Op op) { return op == Op::Unlink || op == Op::FreeReused || op == Op::Reinstate; }
    static bool extends_run(Record& r, Op op, uint32_t id, uint32_t b, int32_t position) {
        if (r.op != op || r.b != b || r.position != position) return false;
        const int64_t from = r.a, to = id;
        if (r.index == 1) {
            if (to != from + 1 && to != from - 1) return false;
            r.step = static_cast<int8_t>(to - from);
        } else if (to != from + r.step * r.index) {
            return false;
        }
        ++r.index;
        return true;
    }

    // In blocks of 32 KB: a change that records tens of thousands (a requirement posed on a
    // long channel) neither copies the log as it grows nor maps fresh pages for it (a doubling
    // vector given back after each change did both, nearly half the time of posing).
    ChunkedArray<Record, 10> records_;
    ChunkedArray<uint32_t, 13> positions_;  // the Reinstate runs' packed positions, in record order
    std::vector<Inverse> closures_;
    size_t sealed_ = 0;  // the records' count at the newest mark
};

}  // namespace mien
