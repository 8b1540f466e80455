#include "field_series.h"

#include <deal.II/base/data_out_base.h>

#include <filesystem>
#include <fstream>

namespace heart
{
  FieldSeries::FieldSeries(MPI_Comm comm, const std::string &output_dir, const std::string &name)
    : fields(output_dir + "/fields")
    , pvd(output_dir + "/" + name + ".pvd")
  {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    root = rank == 0;
    if (root)
      std::filesystem::create_directories(fields);
    MPI_Barrier(comm);
  }

  void FieldSeries::add(double t, const std::string &pvtu)
  {
    entries.emplace_back(t, "fields/" + pvtu);
    if (!root)
      return;
    std::ofstream out(pvd);
    dealii::DataOutBase::write_pvd_record(out, entries);
  }
} // namespace heart
