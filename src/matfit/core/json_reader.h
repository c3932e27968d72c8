// Typed, strict reading of JSON objects (STYLE.md habit 5): every key read is marked, finish()
// rejects the rest with a suggestion, and every error names the file and the dotted field path.
#pragma once

#include <array>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace matfit {

using Json = nlohmann::json;

// Parses text; on a syntax error throws InputError "file: line L, column C: ...".
Json parse_json_text(const std::string& text, const std::string& file);
// Reads and parses a file; "file not found" and syntax errors are InputErrors naming it.
Json parse_json_file(const std::string& path);

// Closest of `candidates` to `word` by edit distance, or "" when none is close.
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);
// "'a', 'b' or 'c'": the names an error message says were expected.
std::string quoted_alternatives(const std::vector<std::string>& names);

class JsonObject {
public:
    // `path` is the dotted location of this object inside the file ("" for the root).
    JsonObject(const Json& j, std::string file, std::string path);

    bool has(const std::string& key) const;
    const Json& raw(const std::string& key);  // marks the key read; throws if missing

    double number(const std::string& key);
    double number(const std::string& key, double fallback);
    int integer(const std::string& key);
    int integer(const std::string& key, int fallback);
    std::size_t count(const std::string& key);  // a non-negative integer
    bool boolean(const std::string& key);
    std::string string(const std::string& key);
    std::string string(const std::string& key, const std::string& fallback);
    std::array<double, 3> vec3(const std::string& key);
    std::array<double, 3> vec3(const std::string& key, const std::array<double, 3>& fallback);
    std::vector<std::string> string_list(const std::string& key);
    JsonObject object(const std::string& key);
    std::vector<JsonObject> object_list(const std::string& key);

    // Throws for any key not read, suggesting the closest known key.
    void finish(const std::vector<std::string>& also_allowed = {}) const;

    std::string field(const std::string& key) const;  // "camera.fov_y_deg"
    const std::string& file() const { return m_file; }
    [[noreturn]] void fail(const std::string& key, const std::string& what) const;

private:
    const Json* m_json;
    std::string m_file, m_path;
    mutable std::set<std::string> m_read;
};

}  // namespace matfit
