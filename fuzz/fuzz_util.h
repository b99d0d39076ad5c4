// Shared by the libFuzzer targets and the seed maker: the framing of inputs that stand for
// several files, and a scratch folder per process.
//
// A framed input is a sequence of parts, each a little-endian u32 length and that many bytes;
// a truncated last part is cut to what is there. Thread-compatible (libFuzzer runs one input at a
// time per process).
#ifndef NGF_FUZZ_FUZZ_UTIL_H_
#define NGF_FUZZ_FUZZ_UTIL_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ngf::fuzz {

// The files of a GraspNet-1Billion camera folder the graspnet target's parts become, in order:
// relative to the camera folder, except the id list (relative to the scene folder).
inline constexpr std::array<const char*, 8> kGraspNetFolderFiles = {"camK.npy",
                                                                    "camera_poses.npy",
                                                                    "cam0_wrt_table.npy",
                                                                    "../object_id_list.txt",
                                                                    "annotations/0000.xml",
                                                                    "depth/0000.png",
                                                                    "rgb/0000.png",
                                                                    "label/0000.png"};

// At most `max_parts` parts of `data` (fewer when it ends first).
std::vector<std::string_view> SplitFrames(const uint8_t* data, size_t size, size_t max_parts);
// The framed form of `parts` (the inverse of SplitFrames), for seeds.
std::string Frame(const std::vector<std::string>& parts);

// A folder of this process under $TMPDIR (or /tmp), created on first use.
const std::string& ScratchDir();
// Writes `bytes` to `path` (plain, not atomic: scratch files only); aborts on failure.
void WriteScratchFile(const std::string& path, std::string_view bytes);

}  // namespace ngf::fuzz

#endif  // NGF_FUZZ_FUZZ_UTIL_H_
