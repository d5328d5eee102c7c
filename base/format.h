#pragma once
/// printf-style formatting into a std::string of exactly the needed size: no fixed buffer, so a
/// large value (a reward of 1e308, a long name) can never truncate or merge output rows.

#include <string>

namespace vp::io {

/// Like std::snprintf, but returns the whole formatted text however long it is.
std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace vp::io
