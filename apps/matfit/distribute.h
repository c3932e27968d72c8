// Spreading a study's independent fits over MPI ranks (OpenMPI) when matfit runs under mpirun;
// a plain run never calls MPI. Rank r runs the jobs j with j % size == r; rank 0 collects every
// job's record and writes the files.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace matfit::app {

class Distribution {
public:
    Distribution();  // initialises MPI only when launched by mpirun (its environment is set)
    ~Distribution();
    Distribution(const Distribution&) = delete;
    Distribution& operator=(const Distribution&) = delete;

    int rank() const { return m_rank; }
    int size() const { return m_size; }
    bool mine(std::size_t job) const { return static_cast<int>(job % static_cast<std::size_t>(m_size)) == m_rank; }
    // Every rank passes the records of its jobs; rank 0 gets all `jobs` records in job order
    // (the other ranks get an empty vector).
    std::vector<std::string> gather(const std::vector<std::pair<std::size_t, std::string>>& mine,
                                    std::size_t jobs) const;

private:
    bool m_mpi = false;
    int m_rank = 0, m_size = 1;
};

}  // namespace matfit::app
