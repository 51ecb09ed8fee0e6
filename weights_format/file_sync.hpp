#pragma once
// Durability for atomic writes: a file written to a temporary and renamed over its path is only
// there after a crash if the file's bytes and the folder's new entry both reached the disk.
#include <filesystem>

namespace toho::weights {

// fsync(2) of the file at `path`; throws toho::Error naming it when that fails.
void sync_file(const std::filesystem::path& path);
// fsync(2) of the folder holding `path`, after a rename into it (best effort where the file
// system cannot sync a folder: EINVAL is not an error).
void sync_parent_folder(const std::filesystem::path& path);

}  // namespace toho::weights
