#include "matfit/optim/trace.h"

#include <algorithm>
#include <cmath>

namespace matfit::optim {

TracedObjective::TracedObjective(const Objective& inner) : m_inner(inner), m_t0(std::chrono::steady_clock::now()) {}

void TracedObjective::record(std::size_t index, double error, std::span<const double> x) const {
    const std::lock_guard lock(m_mutex);
    m_entries.push_back(Entry{index + 1, std::chrono::duration<double>(std::chrono::steady_clock::now() - m_t0).count(),
                              error, std::vector<double>(x.begin(), x.end())});
}

double TracedObjective::seconds() const {
    const std::lock_guard lock(m_mutex);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_t0).count();
}

void TracedObjective::restore(std::vector<Entry> improvements, std::size_t evaluations, double seconds) {
    const std::lock_guard lock(m_mutex);
    m_entries = std::move(improvements);
    m_next = evaluations;
    m_t0 = std::chrono::steady_clock::now() -
           std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

double TracedObjective::operator()(std::span<const double> x) const {
    const std::size_t index = m_next.fetch_add(1);
    const double e = m_inner(x);
    record(index, e, x);
    return e;
}

void TracedObjective::evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const {
    const std::size_t base = m_next.fetch_add(xs.size());
    m_inner.evaluate(xs, out);
    for (std::size_t i = 0; i < xs.size(); ++i) record(base + i, out[i], xs[i]);
}

std::vector<TracedObjective::Entry> TracedObjective::improvements() const {
    const std::lock_guard lock(m_mutex);
    std::sort(m_entries.begin(), m_entries.end(),
              [](const Entry& a, const Entry& b) { return a.evaluation < b.evaluation; });
    std::vector<Entry> out;
    for (auto& e : m_entries)
        if (!std::isnan(e.error) && (out.empty() || e.error < out.back().error)) out.push_back(std::move(e));
    // An entry beaten by an earlier one stays beaten whatever arrives later: keep only these, so
    // that calling this after every generation (checkpoints) costs what is new, not the whole run.
    m_entries = out;
    return out;
}

std::optional<TracedObjective::Entry> TracedObjective::best() const {
    const std::lock_guard lock(m_mutex);
    const Entry* b = nullptr;
    for (const Entry& e : m_entries)
        if (!std::isnan(e.error) && (!b || e.error < b->error || (e.error == b->error && e.evaluation < b->evaluation)))
            b = &e;
    if (!b) return std::nullopt;
    return *b;
}

}  // namespace matfit::optim
