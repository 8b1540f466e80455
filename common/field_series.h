#pragma once

#include <mpi.h>

#include <string>
#include <utility>
#include <vector>

namespace dealii
{
  template <int dim, int spacedim>
  class DataOutInterface;
}

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;

  /// Collective: writes `out` as <dir>/<name>_<index>.*.vtu with their .pvtu record (the file
  /// name returned). A file that cannot be written (a full disk, a folder that went away) is a
  /// RunError naming the files and the system's reason, instead of the stream's bare failure.
  std::string write_pvtu(const dealii::DataOutInterface<3, 3> &out, const std::string &dir, const std::string &name,
                         unsigned int index, MPI_Comm comm);

  /// A ParaView time series: .pvtu files in <output>/fields/ and <output>/<name>.pvd, which
  /// lists them with their simulated times. The .pvd is rewritten at every addition, so that a
  /// run that dies leaves a readable series.
  class FieldSeries
  {
  public:
    /// Collective: the root creates <output>/fields and every rank waits for it.
    FieldSeries(MPI_Comm comm, const std::string &output_dir, const std::string &name);
    const std::string &directory() const { return fields; }
    /// `pvtu` is a file name in directory() (what SimplexSpace::write returns), at time t [s].
    void        add(double t, const std::string &pvtu);
    std::size_t size() const { return entries.size(); }
    /// The times and files listed so far, into a checkpoint and back: a restarted run lists
    /// the earlier files and overwrites those written after the checkpoint.
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in);

  private:
    void write_pvd() const;

    bool                                        root;
    std::string                                 name, fields, pvd;
    std::vector<std::pair<double, std::string>> entries;
  };
} // namespace heart
