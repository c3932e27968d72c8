#include "matfit/core/json_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"

namespace matfit {

Json parse_json_text(const std::string& text, const std::string& file) {
    try {
        return Json::parse(text);
    } catch (const Json::parse_error& e) {
        // nlohmann reports a byte offset (1-based, pointing just past the offending token).
        std::size_t line = 1, col = 1;
        const std::size_t end = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
        for (std::size_t i = 0; i < end; ++i) {
            if (text[i] == '\n') {
                ++line;
                col = 1;
            } else {
                ++col;
            }
        }
        std::string what = e.what();
        const auto pos = what.find("syntax error");
        if (pos != std::string::npos) what = what.substr(pos);
        throw_input_error(
            file, "", "invalid JSON at line " + std::to_string(line) + ", column " + std::to_string(col) + ": " + what);
    } catch (const Json::exception& e) {
        // Not a syntax error but still the file's fault: a number too large for a double (found by
        // fuzz_scene, fuzz/regressions/scene/number-overflow), invalid UTF-8 and the like.
        std::string what = e.what();
        if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
        throw_input_error(file, "", "invalid JSON: " + what);
    }
}

Json parse_json_file(const std::string& path) {
    if (!file_exists(path)) throw_input_error(path, "", "file not found");
    if (is_folder(path)) throw_input_error(path, "", "is a directory, expected a JSON file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw_input_error(path, "", "cannot open file");
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_json_text(ss.str(), path);
}

static std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                              std::tolower(static_cast<unsigned char>(b[j - 1]));
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
        }
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

std::string quoted_alternatives(const std::vector<std::string>& names) {
    std::string out;
    for (std::size_t i = 0; i < names.size(); ++i)
        out += (i == 0 ? "'" : i + 1 == names.size() ? " or '" : ", '") + names[i] + "'";
    return out;
}

std::string closest_match(const std::string& word, const std::vector<std::string>& candidates) {
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const auto& c : candidates) {
        const std::size_t d = edit_distance(word, c);
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    }
    const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
    return best_d <= limit ? best : std::string();
}

static const char* type_name(const Json& j) { return j.type_name(); }

JsonObject::JsonObject(const Json& j, std::string file, std::string path)
    : m_json(&j), m_file(std::move(file)), m_path(std::move(path)) {
    if (!j.is_object())
        throw_input_error(m_file, m_path.empty() ? "" : m_path,
                          std::string("expected a JSON object, found ") + type_name(j));
}

std::string JsonObject::field(const std::string& key) const { return m_path.empty() ? key : m_path + "." + key; }

void JsonObject::fail(const std::string& key, const std::string& what) const {
    throw_input_error(m_file, key.empty() ? m_path : field(key), what);
}

bool JsonObject::has(const std::string& key) const { return m_json->contains(key); }

const Json& JsonObject::raw(const std::string& key) {
    if (!has(key)) {
        // A misspelt field is the usual cause: name it.
        std::string msg = "missing required field";
        for (auto it = m_json->begin(); it != m_json->end(); ++it)
            if (closest_match(it.key(), {key}) == key) {
                msg += " (found '" + it.key() + "': did you mean '" + key + "'?)";
                break;
            }
        fail(key, msg);
    }
    m_read.insert(key);
    return (*m_json)[key];
}

double JsonObject::number(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_number()) fail(key, std::string("expected a number, found ") + type_name(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(key, "expected a finite number");
    return d;
}

double JsonObject::number(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }

int JsonObject::integer(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_number_integer())
        fail(key, std::string("expected an integer, found ") + (v.is_number() ? v.dump() : type_name(v)));
    const auto i = v.get<long long>();
    if (i < -(1LL << 31) || i > (1LL << 31) - 1) fail(key, "integer out of range");
    return static_cast<int>(i);
}

int JsonObject::integer(const std::string& key, int fallback) { return has(key) ? integer(key) : fallback; }

std::size_t JsonObject::count(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_number_unsigned()) fail(key, std::string("expected a count (an integer >= 0), found ") + v.dump());
    return v.get<std::size_t>();
}

bool JsonObject::boolean(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_boolean()) fail(key, std::string("expected true or false, found ") + type_name(v));
    return v.get<bool>();
}

std::string JsonObject::string(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_string()) fail(key, std::string("expected a string, found ") + type_name(v));
    return v.get<std::string>();
}

std::string JsonObject::string(const std::string& key, const std::string& fallback) {
    return has(key) ? string(key) : fallback;
}

std::array<double, 3> JsonObject::vec3(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_array() || v.size() != 3) fail(key, "expected an array of 3 numbers, found " + v.dump());
    std::array<double, 3> out{};
    for (int i = 0; i < 3; ++i) {
        if (!v[i].is_number()) fail(key, "expected an array of 3 numbers, found " + v.dump());
        out[i] = v[i].get<double>();
    }
    return out;
}

std::array<double, 3> JsonObject::vec3(const std::string& key, const std::array<double, 3>& fallback) {
    return has(key) ? vec3(key) : fallback;
}

std::vector<std::string> JsonObject::string_list(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_array()) fail(key, std::string("expected an array of strings, found ") + type_name(v));
    std::vector<std::string> out;
    for (const auto& e : v) {
        if (!e.is_string()) fail(key, "expected an array of strings, found " + v.dump());
        out.push_back(e.get<std::string>());
    }
    return out;
}

JsonObject JsonObject::object(const std::string& key) { return JsonObject(raw(key), m_file, field(key)); }

std::vector<JsonObject> JsonObject::object_list(const std::string& key) {
    const Json& v = raw(key);
    if (!v.is_array()) fail(key, std::string("expected an array of objects, found ") + type_name(v));
    std::vector<JsonObject> out;
    for (std::size_t i = 0; i < v.size(); ++i)
        out.emplace_back(v[i], m_file, field(key) + "[" + std::to_string(i) + "]");
    return out;
}

void JsonObject::finish(const std::vector<std::string>& also_allowed) const {
    std::vector<std::string> known(m_read.begin(), m_read.end());
    known.insert(known.end(), also_allowed.begin(), also_allowed.end());
    for (auto it = m_json->begin(); it != m_json->end(); ++it) {
        if (m_read.count(it.key()) ||
            std::find(also_allowed.begin(), also_allowed.end(), it.key()) != also_allowed.end())
            continue;
        std::string msg = "unknown field '" + it.key() + "'";
        const std::string s = closest_match(it.key(), known);
        if (!s.empty()) msg += "; did you mean '" + s + "'?";
        throw_input_error(m_file, m_path, msg);
    }
}

}  // namespace matfit
