// libFuzzer target for the .json start pose reader (cli/start_pose.cpp, docs/USAGE.md, "Start
// poses"): the input written to a file ending in .json and read by StartPoses::get as
// --start-pose reads it. It must give a finite 55 x 6 pose (and a translation when the file has
// one) or raise one toho::Error or toho::cli::UsageError; a crash, a sanitizer report, another
// exception (a nlohmann type error), a hang, an allocation past -malloc_limit_mb or a pose that
// is not 330 finite numbers is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "cli/commands.hpp"
#include "cli/start_pose.hpp"
#include "tests/fuzz/fuzz_temp_file.hpp"
#include "toho/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const toho::fuzz::TempFile file(".json");
  static const toho::BodyModel body;  // StartPoses keeps it for .npz files; a .json one never uses it
  const std::string& path = file.write(data, size);
  toho::cli::StartPoses poses(body);  // a new one per input: get() caches by path
  try {
    const toho::cli::StartPose& pose = poses.get(path);
    bool finite = pose.pose_6d != nullptr && pose.pose_6d->size() == 6 * toho::kBodyJoints;
    if (finite) {
      for (const float v : *pose.pose_6d) finite = finite && std::isfinite(v);
    }
    if (pose.translation) {
      for (const float v : *pose.translation) finite = finite && std::isfinite(v);
    }
    if (!finite) {
      std::fprintf(stderr, "StartPoses::get accepted a start pose that is not 55 x 6 finite numbers\n");
      std::abort();
    }
  } catch (const toho::Error&) {
  } catch (const toho::cli::UsageError&) {
  }
  return 0;
}
