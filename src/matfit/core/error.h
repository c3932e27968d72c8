// Error channels (STYLE.md habit 4):
//  - InputError: bad user input (a file, a field, a flag). Carries the location in its message;
//    only main() turns it into "matfit: error: ..." and exit code 2.
//  - MATFIT_CHECK: a broken internal invariant; prints both sides and aborts the operation
//    by throwing InternalError (exit code 1), so a bug never passes silently.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace matfit {

class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class InternalError : public std::logic_error {
public:
    using std::logic_error::logic_error;
};

// "file: field: what" with empty parts left out.
std::string located(const std::string& file, const std::string& field, const std::string& what);

[[noreturn]] void throw_input_error(const std::string& file, const std::string& field, const std::string& what);

namespace detail {
template <typename A, typename B>
[[noreturn]] void check_failed(const char* expr, const A& a, const B& b, const char* file, int line) {
    std::ostringstream os;
    os << "internal check failed at " << file << ":" << line << ": " << expr << " (" << a << " vs " << b << ")";
    throw InternalError(os.str());
}
[[noreturn]] void check_failed(const char* expr, const char* file, int line);
}  // namespace detail

}  // namespace matfit

#define MATFIT_CHECK(cond)                                                      \
    do {                                                                        \
        if (!(cond)) ::matfit::detail::check_failed(#cond, __FILE__, __LINE__); \
    } while (0)
#define MATFIT_CHECK_OP(a, op, b)                                                                         \
    do {                                                                                                  \
        if (!((a)op(b))) ::matfit::detail::check_failed(#a " " #op " " #b, (a), (b), __FILE__, __LINE__); \
    } while (0)
#define MATFIT_CHECK_LT(a, b) MATFIT_CHECK_OP(a, <, b)
#define MATFIT_CHECK_LE(a, b) MATFIT_CHECK_OP(a, <=, b)
#define MATFIT_CHECK_EQ(a, b) MATFIT_CHECK_OP(a, ==, b)
