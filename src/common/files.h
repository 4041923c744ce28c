// Files every module writes and reads the same way.
#pragma once

#include <string>

namespace travsim {

/// Writes `text` to `path` through a temporary file and a rename, so a reader (or a crash) never sees
/// half a file. Throws InputError naming the path when it cannot be written.
void writeFileAtomically(const std::string& path, const std::string& text);

/// The whole file. Throws InputError naming the path when it cannot be read.
std::string readFile(const std::string& path);

}  // namespace travsim
