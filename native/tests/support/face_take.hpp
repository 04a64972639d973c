// A small face for tests through the C ABI: five ARKit channels and the requirements that make
// every kind of change interact (a range and a speed on every key, two smiles kept level and
// aligned key for key, a jaw limit over one second).
#pragma once

namespace mien::test_data {

inline constexpr const char* kFaceChannels[] = {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft",
                                                "mouthSmileRight"};

inline constexpr const char* kFaceRequirements = R"(set = "face"
source = "physical"

[[requirement]]
name = "range"
scope = "general"
constraint = "v in [0, 0.95]"

[[requirement]]
name = "speed"
scope = "general"
constraint = "(v1 - v0) / (t1 - t0) in [-9/s, 9/s]"

[[requirement]]
name = "smile-even"
scope = "coupled"
channels = ["mouthSmileLeft", "mouthSmileRight"]
align = true
constraint = "v0 - v1 in [-0.25, 0.25]"

[[requirement]]
name = "jaw-late"
scope = "channel"
channel = "jawOpen"
during = ["1s", "2s"]
constraint = "v <= 0.7"
)";

}  // namespace mien::test_data
