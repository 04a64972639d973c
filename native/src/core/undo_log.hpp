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

    // The elementary inverses; the model gives each its meaning (Model::undo_record).
    enum class Op : uint8_t {
        Closure,          // closures_[a]
        AssignValue,      // variable a back to grid index `index` and exact value `exact`
        Unlink,           // constraint a leaves the lists of its slots' variables in mask b (it is last there)
        Relink,           // constraint b back into variable a's list at `position`
        ReviveConstraint, // constraint a alive again (it has no expression)
        FreeReused,       // constraint a, added in a free slot: Unlink, then dead again with core flags `position`
    };
    struct Record {
        Op op = Op::Closure;
        uint32_t a = 0, b = 0;
        int32_t position = 0;
        int64_t index = 0;
        double exact = 0;
    };
    static_assert(sizeof(Record) == 32);

    // Where a change began.
    struct Mark {
        size_t records = 0, closures = 0;
    };

    UndoLog() = default;
    // A copy of a model is a new model: it starts with nothing to undo.
    UndoLog(const UndoLog&) {}
    UndoLog& operator=(const UndoLog&) {
        records_ = {};
        closures_.clear();
        return *this;
    }
    UndoLog(UndoLog&&) noexcept = default;
    UndoLog& operator=(UndoLog&&) noexcept = default;

    void record(const Record& r) { records_.push_back(r); }
    void record(Inverse inverse) {
        closures_.push_back(std::move(inverse));
        records_.push_back(Record{Op::Closure, static_cast<uint32_t>(closures_.size() - 1)});
    }
    Mark mark() const { return {records_.size(), closures_.size()}; }
    // The newest record (not a closure), to complete what it says as the change proceeds.
    Record& last() { return records_.back(); }

    // Replays the inverses recorded after `mark`, newest first, and forgets them: closures are
    // called, the other records go to replay(record).
    template <class Replay>
    void undo_to(Mark mark, Model& model, Replay&& replay) {
        while (records_.size() > mark.records) {
            const Record r = records_.back();
            records_.truncate(records_.size() - 1);
            if (r.op != Op::Closure) {
                replay(r);
                continue;
            }
            Inverse inverse = std::move(closures_.back());
            closures_.pop_back();
            inverse(model);
        }
    }
    // Forgets the inverses recorded after `mark` (the change succeeded). A log that grew
    // large for one big change gives its memory back.
    void drop_to(Mark mark) {
        records_.truncate(mark.records);
        closures_.resize(mark.closures);
        if (mark.closures == 0 && closures_.capacity() > kKeptCapacity) std::vector<Inverse>().swap(closures_);
    }

private:
    static constexpr size_t kKeptCapacity = 4096;
    // In blocks of 32 KB: a change that records tens of thousands (a requirement posed on a
    // long channel) neither copies the log as it grows nor maps fresh pages for it (a doubling
    // vector given back after each change did both, nearly half the time of posing), and the
    // blocks go back when the change ends.
    ChunkedArray<Record, 10> records_;
    std::vector<Inverse> closures_;
};

}  // namespace mien
