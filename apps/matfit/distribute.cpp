#include "distribute.h"

#include <mpi.h>

#include <cstdlib>
#include <sstream>

#include "matfit/core/error.h"

namespace matfit::app {

Distribution::Distribution() {
    // mpirun (OpenMPI, or a PMI launcher) sets these; without them this is a single process.
    if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMI_SIZE")) return;
    int ok = 0;
    MPI_Initialized(&ok);
    if (!ok) MPI_Init(nullptr, nullptr);
    m_mpi = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &m_size);
}

Distribution::~Distribution() {
    if (m_mpi) MPI_Finalize();
}

std::vector<std::string> Distribution::gather(const std::vector<std::pair<std::size_t, std::string>>& mine,
                                              std::size_t jobs) const {
    std::vector<std::string> all(jobs);
    if (!m_mpi) {
        for (const auto& [j, rec] : mine) all[j] = rec;
        return all;
    }
    // Each rank's records as "job length\n" + bytes, gathered on rank 0.
    std::string blob;
    for (const auto& [j, rec] : mine) blob += std::to_string(j) + " " + std::to_string(rec.size()) + "\n" + rec;
    const int len = static_cast<int>(blob.size());
    std::vector<int> lens(m_rank == 0 ? m_size : 0), offsets;
    MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string joined;
    if (m_rank == 0) {
        int total = 0;
        for (int l : lens) {
            offsets.push_back(total);
            total += l;
        }
        joined.resize(static_cast<std::size_t>(total));
    }
    MPI_Gatherv(blob.data(), len, MPI_CHAR, joined.data(), lens.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
    if (m_rank != 0) return {};
    std::size_t pos = 0;
    while (pos < joined.size()) {
        const std::size_t nl = joined.find('\n', pos);
        std::istringstream head(joined.substr(pos, nl - pos));
        std::size_t j = 0, n = 0;
        head >> j >> n;
        MATFIT_CHECK_LT(j, jobs);
        all[j] = joined.substr(nl + 1, n);
        pos = nl + 1 + n;
    }
    return all;
}

}  // namespace matfit::app
