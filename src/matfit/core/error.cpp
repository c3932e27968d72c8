#include "matfit/core/error.h"

namespace matfit {

std::string located(const std::string& file, const std::string& field, const std::string& what) {
    std::string s;
    if (!file.empty()) s += file + ": ";
    if (!field.empty()) s += field + ": ";
    return s + what;
}

void throw_input_error(const std::string& file, const std::string& field, const std::string& what) {
    throw InputError(located(file, field, what));
}

namespace detail {
void check_failed(const char* expr, const char* file, int line) {
    std::ostringstream os;
    os << "internal check failed at " << file << ":" << line << ": " << expr;
    throw InternalError(os.str());
}
}  // namespace detail

}  // namespace matfit
