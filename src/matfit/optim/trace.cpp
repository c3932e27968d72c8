#include "matfit/optim/trace.h"

#include <algorithm>
#include <cmath>

namespace matfit::optim {

TracedObjective::TracedObjective(const Objective& inner) : m_inner(inner), m_t0(std::chrono::steady_clock::now()) {}

void TracedObjective::record(std::size_t index, double error, std::span<const double> x) const {
    Entry e{index + 1, std::chrono::duration<double>(std::chrono::steady_clock::now() - m_t0).count(), error,
            std::vector<double>(x.begin(), x.end())};
    const std::lock_guard lock(m_mutex);
    m_entries.push_back(std::move(e));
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
    std::vector<Entry> all;
    {
        const std::lock_guard lock(m_mutex);
        all = m_entries;
    }
    std::sort(all.begin(), all.end(), [](const Entry& a, const Entry& b) { return a.evaluation < b.evaluation; });
    std::vector<Entry> out;
    for (auto& e : all)
        if (!std::isnan(e.error) && (out.empty() || e.error < out.back().error)) out.push_back(std::move(e));
    return out;
}

}  // namespace matfit::optim
