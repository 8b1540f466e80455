#include "field_series.h"

#include "checkpoint.h"

#include "errors.h"

#include <deal.II/base/data_out_base.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace heart
{
  FieldSeries::FieldSeries(MPI_Comm comm, const std::string &output_dir, const std::string &name)
    : name(name)
    , fields(output_dir + "/fields")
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
    write_pvd();
  }

  void FieldSeries::save(CheckpointWriter &out) const
  {
    std::vector<double> times;
    std::string         files;
    for (const auto &[t, file] : entries)
      times.push_back(t), files += file + '\n';
    out.add("series " + name + " times", times);
    out.add_record("series " + name + " files", std::vector<char>(files.begin(), files.end()));
  }

  void FieldSeries::restore(const CheckpointReader &in)
  {
    const std::vector<double> times = in.get("series " + name + " times");
    const std::vector<char>   files = in.get_records<char>("series " + name + " files");
    std::istringstream        lines(std::string(files.begin(), files.end()));
    entries.clear();
    for (const double t : times)
    {
      std::string file;
      std::getline(lines, file);
      entries.emplace_back(t, file);
    }
    write_pvd();
  }

  void FieldSeries::write_pvd() const
  {
    if (!root)
      return;
    // Written aside and renamed: a write that fails (a full disk) leaves the last whole record.
    const std::string aside = pvd + ".tmp";
    {
      std::ofstream out(aside);
      dealii::DataOutBase::write_pvd_record(out, entries);
      out.flush();
      if (out)
        {
          out.close();
          if (out && std::rename(aside.c_str(), pvd.c_str()) == 0)
            return;
        }
    }
    const int error = errno;
    std::remove(aside.c_str());
    throw RunError("cannot write the ParaView series '" + pvd + "': " + std::strerror(error) +
                   " (it keeps the " + std::to_string(entries.size() - 1) + " earlier times)");
  }

  std::string write_pvtu(const dealii::DataOutInterface<3, 3> &out, const std::string &dir, const std::string &name,
                         unsigned int index, MPI_Comm comm)
  {
    try
      {
        return out.write_vtu_with_pvtu_record(dir + "/", name, index, comm, 4);
      }
    catch (const dealii::ExceptionBase &)
      {
        throw RunError("cannot write the field files '" + dir + "/" + name + "' of output " + std::to_string(index) +
                       ": " + std::strerror(errno));
      }
  }
} // namespace heart
