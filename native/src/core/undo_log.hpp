// What a model change overwrote, so that a failed change can be taken back exactly without a
// copy of the model: the model records an inverse for every element it modifies that existed
// before the change began, and only the high-water marks of what it appended (appended
// elements are dropped as a whole). Rolling back replays the inverses newest first, so each
// one finds the model exactly as it left it.
#pragma once

#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

namespace mien {

class Model;

class UndoLog {
public:
    using Inverse = std::function<void(Model&)>;

    UndoLog() = default;
    // A copy of a model is a new model: it starts with nothing to undo.
    UndoLog(const UndoLog&) {}
    UndoLog& operator=(const UndoLog&) {
        entries_.clear();
        return *this;
    }
    UndoLog(UndoLog&&) noexcept = default;
    UndoLog& operator=(UndoLog&&) noexcept = default;

    void record(Inverse inverse) { entries_.push_back(std::move(inverse)); }
    size_t size() const { return entries_.size(); }
    // Replays the inverses recorded after `mark`, newest first, and forgets them.
    void undo_to(size_t mark, Model& model) {
        while (entries_.size() > mark) {
            Inverse inverse = std::move(entries_.back());
            entries_.pop_back();
            inverse(model);
        }
    }
    // Forgets the inverses recorded after `mark` (the change succeeded). A log that grew
    // large for one big change gives its memory back.
    void drop_to(size_t mark) {
        entries_.resize(mark);
        if (mark == 0 && entries_.capacity() > kKeptCapacity) std::vector<Inverse>().swap(entries_);
    }

private:
    static constexpr size_t kKeptCapacity = 4096;
    std::vector<Inverse> entries_;
};

}  // namespace mien
