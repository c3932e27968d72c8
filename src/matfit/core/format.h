// printf-style formatting into a std::string, any length (two passes of snprintf).
#pragma once

#include <cstdio>
#include <string>

namespace matfit {

template <typename... Args>
std::string format(const char* fmt, Args... args) {
    const int n = std::snprintf(nullptr, 0, fmt, args...);
    if (n <= 0) return {};
    std::string s(static_cast<std::size_t>(n) + 1, '\0');
    std::snprintf(s.data(), s.size(), fmt, args...);
    s.pop_back();
    return s;
}

}  // namespace matfit
