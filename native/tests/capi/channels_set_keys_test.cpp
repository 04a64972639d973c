// Loading several channels in one call from keys laid out as Blender stores them
// (mien_channels_set_keys), and the channels a restored state reports as changed.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "mien/mien.h"
#include "support/face_take.hpp"

namespace {

using mien::test_data::kFaceChannels;
using mien::test_data::kFaceRequirements;

// The channels the tests load (indices into kFaceChannels): the jaw and the two smiles, which
// an aligning requirement pairs key for key.
constexpr mien_channel_id kJaw = 0, kLeft = 3, kRight = 4;
constexpr mien_channel_id kLoaded[] = {kJaw, kLeft, kRight};

struct Face {
    mien_model* m = nullptr;
    explicit Face(bool with_requirements = true) {
        mien_model_options o;
        mien_model_options_default(&o);
        EXPECT_EQ(mien_model_create(&o, &m), MIEN_OK);
        for (const char* name : kFaceChannels) {
            mien_channel_id id = -1;
            EXPECT_EQ(mien_channel_add(m, name, 0, 1, 0, &id), MIEN_OK) << mien_last_error();
        }
        if (with_requirements) EXPECT_EQ(mien_requirements_load_string(m, kFaceRequirements, "face.toml"), MIEN_OK) << mien_last_error();
    }
    ~Face() { mien_model_destroy(m); }
    Face(const Face&) = delete;
    Face& operator=(const Face&) = delete;

    struct Cps {
        std::vector<mien_cp_id> ids;
        std::vector<double> times, values;
        bool operator==(const Cps&) const = default;
    };
    Cps cps(mien_channel_id c) const {
        int32_t n = 0;
        EXPECT_EQ(mien_channel_cp_count(m, c, &n), MIEN_OK);
        Cps out;
        out.ids.resize(static_cast<size_t>(n));
        out.times.resize(static_cast<size_t>(n));
        out.values.resize(static_cast<size_t>(n));
        EXPECT_EQ(mien_channel_get_cps(m, c, out.ids.data(), out.times.data(), out.values.data(), n), MIEN_OK);
        return out;
    }
    std::string check() const {
        const char* out = nullptr;
        EXPECT_EQ(mien_check_json(m, &out), MIEN_OK) << mien_last_error();
        return out ? out : "";
    }
    std::vector<mien_channel_id> changed() const {
        std::vector<mien_channel_id> out(5);
        int32_t n = 0;
        EXPECT_EQ(mien_model_changed_channels(m, out.data(), 5, &n), MIEN_OK);
        out.resize(static_cast<size_t>(n));
        return out;
    }
};

// Frame, value pairs as Blender's co array holds them; a peak over the range on channel 0.
std::vector<float> keys_of(int channel, int n) {
    std::vector<float> co;
    for (int i = 0; i < n; ++i) {
        co.push_back(static_cast<float>(1 + 3 * i));
        co.push_back(static_cast<float>(channel == kJaw && i == 2 ? 0.99 : 0.1 + 0.05 * ((i + channel) % 5)));
    }
    return co;
}

mien_status load(Face& f, std::vector<mien_channel_id> channels, const std::vector<std::vector<float>>& keys,
                 std::vector<mien_cp_id>* first = nullptr) {
    std::vector<const float*> pointers;
    std::vector<int32_t> counts;
    for (const auto& co : keys) {
        pointers.push_back(co.data());
        counts.push_back(static_cast<int32_t>(co.size() / 2));
    }
    std::vector<mien_cp_id> out(channels.size(), -2);
    const mien_status s = mien_channels_set_keys(f.m, static_cast<int32_t>(channels.size()), channels.data(),
                                                 pointers.data(), counts.data(), out.data());
    if (first) *first = out;
    return s;
}

TEST(ChannelsSetKeys, LoadsWhatSetCpsLoadsChannelByChannel) {
    Face bulk, one_by_one;
    const std::vector<std::vector<float>> keys{keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)};
    std::vector<mien_cp_id> first;
    ASSERT_EQ(load(bulk, {kJaw, kLeft, kRight}, keys, &first), MIEN_OK) << mien_last_error();
    for (size_t k = 0; k < 3; ++k) {
        std::vector<double> t, v;
        for (size_t i = 0; i < keys[k].size(); i += 2) {
            t.push_back(keys[k][i]);
            v.push_back(keys[k][i + 1]);
        }
        ASSERT_EQ(mien_channel_set_cps(one_by_one.m, kLoaded[k], t.data(), v.data(), static_cast<int32_t>(t.size()),
                                       nullptr),
                  MIEN_OK);
    }
    for (size_t k = 0; k < 3; ++k) {
        const Face::Cps a = bulk.cps(kLoaded[k]), b = one_by_one.cps(kLoaded[k]);
        EXPECT_EQ(a.times, b.times);
        EXPECT_EQ(a.values, b.values);
        ASSERT_FALSE(a.ids.empty());
        for (size_t i = 0; i < a.ids.size(); ++i) EXPECT_EQ(a.ids[i], first[k] + static_cast<int64_t>(i));
    }
    // The templates were expanded over the loaded keys as they are by mien_channel_set_cps: the
    // same violations (the peak over the range) are found.
    EXPECT_EQ(bulk.check(), one_by_one.check());
    EXPECT_NE(bulk.check().find("range"), std::string::npos);
    std::vector<mien_channel_id> changed = bulk.changed();
    std::sort(changed.begin(), changed.end());
    EXPECT_EQ(changed, (std::vector<mien_channel_id>{kJaw, kLeft, kRight}));
}

TEST(ChannelsSetKeys, ReplacesTheKeysOfTheChannelsGivenOnly) {
    Face f;
    ASSERT_EQ(load(f, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)}), MIEN_OK);
    const Face::Cps smiles[] = {f.cps(kLeft), f.cps(kRight)};
    std::vector<mien_cp_id> first;
    ASSERT_EQ(load(f, {kJaw}, {keys_of(kJaw, 3)}, &first), MIEN_OK) << mien_last_error();
    EXPECT_EQ(f.cps(kJaw).times, (std::vector<double>{1, 4, 7}));
    EXPECT_EQ(f.cps(kJaw).ids.front(), first[0]);
    EXPECT_EQ(f.cps(kLeft), smiles[0]);
    EXPECT_EQ(f.cps(kRight), smiles[1]);
    EXPECT_EQ(f.changed(), (std::vector<mien_channel_id>{kJaw}));
    ASSERT_EQ(load(f, {kJaw}, {{}}, &first), MIEN_OK) << mien_last_error();
    EXPECT_TRUE(f.cps(kJaw).ids.empty());
    EXPECT_EQ(first[0], -1);  // no key
}

TEST(ChannelsSetKeys, RefusesBadKeysNamingTheChannelAndChangesNothing) {
    Face f;
    ASSERT_EQ(load(f, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)}), MIEN_OK);
    const Face::Cps before[] = {f.cps(kJaw), f.cps(kLeft), f.cps(kRight)};
    const std::string check_before = f.check();

    std::vector<float> unsorted = keys_of(kRight, 5);
    std::swap(unsorted[2], unsorted[4]);  // keys 1 and 2 swap frames
    EXPECT_EQ(load(f, {kJaw, kRight}, {keys_of(kJaw, 4), unsorted}), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("mouthSmileRight"), std::string::npos) << mien_last_error();
    EXPECT_NE(std::string(mien_last_error()).find("keys 1 and 2"), std::string::npos) << mien_last_error();

    std::vector<float> nan_value = keys_of(kLeft, 3);
    nan_value[3] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(load(f, {kLeft}, {nan_value}), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("mouthSmileLeft': key 1"), std::string::npos) << mien_last_error();

    EXPECT_EQ(load(f, {kLeft, kLeft}, {keys_of(kLeft, 3), keys_of(kLeft, 3)}), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("given twice"), std::string::npos) << mien_last_error();
    EXPECT_EQ(load(f, {kJaw, 7}, {keys_of(kJaw, 3), keys_of(kLeft, 3)}), MIEN_ERROR_NOT_FOUND);

    const mien_channel_id one = kJaw;
    const float* null_keys = nullptr;
    const int32_t three = 3, negative = -1;
    EXPECT_EQ(mien_channels_set_keys(f.m, 1, &one, &null_keys, &three, nullptr), MIEN_ERROR_INVALID_ARGUMENT);
    const std::vector<float> co = keys_of(kJaw, 3);
    const float* keys = co.data();
    EXPECT_EQ(mien_channels_set_keys(f.m, 1, &one, &keys, &negative, nullptr), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_channels_set_keys(f.m, -1, &one, &keys, &three, nullptr), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_channels_set_keys(f.m, 1, nullptr, &keys, &three, nullptr), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_channels_set_keys(nullptr, 1, &one, &keys, &three, nullptr), MIEN_ERROR_INVALID_ARGUMENT);

    for (size_t k = 0; k < 3; ++k) EXPECT_EQ(f.cps(kLoaded[k]), before[k]) << kFaceChannels[kLoaded[k]];
    EXPECT_EQ(f.check(), check_before);
}

// The state of the face with its keys loaded, as the add-on saves it on the Key.
std::string saved_state() {
    Face saved;
    EXPECT_EQ(load(saved, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)}), MIEN_OK);
    const char* text = nullptr;
    EXPECT_EQ(mien_state_json(saved.m, &text), MIEN_OK);
    return text ? text : "";
}

TEST(StateRestore, ReportsTheChannelsItChangedAsNoneWhenItMovesNoKey) {
    Face reopened(false);
    ASSERT_EQ(load(reopened, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)}), MIEN_OK);
    const Face::Cps before[] = {reopened.cps(kJaw), reopened.cps(kLeft), reopened.cps(kRight)};
    ASSERT_EQ(mien_state_restore(reopened.m, saved_state().c_str()), MIEN_OK) << mien_last_error();
    EXPECT_TRUE(reopened.changed().empty());
    for (size_t k = 0; k < 3; ++k) EXPECT_EQ(reopened.cps(kLoaded[k]), before[k]) << kFaceChannels[kLoaded[k]];
    Face loaded;
    ASSERT_EQ(load(loaded, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 5)}), MIEN_OK);
    EXPECT_EQ(reopened.check(), loaded.check());
}

TEST(StateRestore, ReportsTheChannelsWherePairingInsertedKeys) {
    // The right smile has a key fewer than the left: the aligning requirement puts a partner key
    // on it at the left's last frame as the state is restored.
    Face reopened(false);
    ASSERT_EQ(load(reopened, {kJaw, kLeft, kRight}, {keys_of(kJaw, 7), keys_of(kLeft, 5), keys_of(kRight, 4)}), MIEN_OK);
    ASSERT_EQ(mien_state_restore(reopened.m, saved_state().c_str()), MIEN_OK) << mien_last_error();
    EXPECT_EQ(reopened.changed(), (std::vector<mien_channel_id>{kRight}));
    EXPECT_EQ(reopened.cps(kRight).times, reopened.cps(kLeft).times);
}

}  // namespace
