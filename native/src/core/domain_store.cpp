#include "core/domain_store.hpp"

namespace mien {

DomainStore::DomainStore(const Model& model, Default fallback)
    : model_(&model), fallback_(fallback), b_(ScratchPool<Buffers>::acquire()) {
    next_epoch();
}

DomainStore::~DomainStore() { ScratchPool<Buffers>::release(std::move(b_)); }

void DomainStore::next_epoch() {
    if (++b_->epoch == 0) {  // wrapped: clear the stamps once every 4 billion epochs
        std::fill(b_->stamp.begin(), b_->stamp.end(), 0);
        b_->epoch = 1;
    }
    epoch_ = b_->epoch;
}

void DomainStore::reset(Default fallback) {
    fallback_ = fallback;
    trail_.clear();
    touched_.clear();
    next_epoch();
}

void DomainStore::grow(VarId v) {
    const size_t n = std::max<size_t>(model_->var_count(), v + 1);
    b_->stamp.resize(n, 0);
    b_->bounds.resize(n, Bounds{0, 0});
}

Interval DomainStore::interval(VarId v) const {
    const Grid& g = model_->grid_of(v);
    return {g.value(lo(v)), g.value(hi(v))};
}

void DomainStore::init(VarId v, int64_t lo, int64_t hi) {
    touch(v);
    b_->bounds[v] = {lo, hi};
}

void DomainStore::undo(size_t mark) {
    while (trail_.size() > mark) {
        const Entry& e = trail_.back();
        b_->bounds[e.var] = {e.lo, e.hi};
        trail_.pop_back();
    }
}

}  // namespace mien
