// Files every module writes and reads the same way.
#pragma once

#include <string>

namespace travsim {

/// Writes `text` to `path` through a temporary file and a rename, so a reader (or a crash) never sees
/// half a file. Throws InputError naming the path when it cannot be written.
void writeFileAtomically(const std::string& path, const std::string& text);

/// The whole file. Throws InputError naming the path when it cannot be read.
std::string readFile(const std::string& path);

/// An exclusive flock (non-blocking) on `path`, created if missing: its descriptor, to close when done,
/// or -1 when another process holds it, `holder_pid` then saying which ("unknown" when it did not say).
/// The holder writes its pid into the file. flock, so a killed process's lock goes with it. Throws
/// InputError naming the path when it cannot be opened.
int lockFileExclusive(const std::string& path, std::string* holder_pid);

}  // namespace travsim
