#include "checkpoint.h"

#include "errors.h"
#include "parallel_hdf5.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

namespace heart
{
  namespace
  {
    namespace fs = std::filesystem;

    std::string file_name(const std::string &participant, unsigned long step)
    {
      char digits[16];
      std::snprintf(digits, sizeof digits, "%09lu", step);
      return participant + ".step" + digits + ".h5";
    }

    /// Complete checkpoints of `participant` in `folder`, by step.
    std::map<unsigned long, fs::path> complete_steps(const std::string &folder, const std::string &participant)
    {
      std::map<unsigned long, fs::path> steps;
      std::error_code                   error;
      const std::regex                  pattern(participant + R"(\.step(\d+)\.h5)");
      for (const auto &entry : fs::directory_iterator(folder, error))
      {
        std::smatch match;
        const std::string name = entry.path().filename().string();
        if (std::regex_match(name, match, pattern))
          steps[std::stoul(match[1])] = entry.path();
      }
      return steps;
    }

    hid_t open_file(const std::string &path, MPI_Comm comm, bool create)
    {
      const hid_t f = coupling::open_parallel_hdf5(path, comm, create);
      if (f < 0)
        throw RunError("checkpoint: cannot " + std::string(create ? "create" : "open") + " '" + path + "'");
      return f;
    }

    /// Writes `count` elements at `offset` of a 1D dataset of `total` elements (collective:
    /// every rank calls it, possibly with count 0).
    void write_slab(hid_t file, const std::string &name, hid_t type, std::uint64_t total, std::uint64_t offset,
                    std::uint64_t count, const void *data)
    {
      hsize_t     dims = std::max<hsize_t>(total, 1);
      const hid_t space = H5Screate_simple(1, &dims, nullptr);
      const hid_t set   = H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (set < 0)
        throw RunError("checkpoint: cannot create the dataset '" + name + "'");
      hsize_t start = offset, n = count;
      if (count > 0)
        H5Sselect_hyperslab(space, H5S_SELECT_SET, &start, nullptr, &n, nullptr);
      else
        H5Sselect_none(space);
      const hid_t memory = H5Screate_simple(1, &n, nullptr);
      if (count == 0)
        H5Sselect_none(memory);
      const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
      H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
      const herr_t status = H5Dwrite(set, type, memory, space, transfer, data);
      const hid_t  length = H5Screate(H5S_SCALAR);
      const hid_t  attribute = H5Acreate2(set, "length", H5T_NATIVE_UINT64, length, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(attribute, H5T_NATIVE_UINT64, &total);
      H5Aclose(attribute);
      for (const hid_t h : {length, memory, space})
        H5Sclose(h);
      H5Pclose(transfer);
      H5Dclose(set);
      if (status < 0)
        throw RunError("checkpoint: cannot write the dataset '" + name + "'");
    }

    template <typename T>
    std::vector<T> read_all(hid_t file, const std::string &path, const std::string &name, hid_t type)
    {
      const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
      if (set < 0)
        throw RunError("checkpoint '" + path + "' has no '" + name + "' (written by another version?)");
      std::uint64_t length = 0;
      const hid_t   attribute = H5Aopen(set, "length", H5P_DEFAULT);
      H5Aread(attribute, H5T_NATIVE_UINT64, &length);
      H5Aclose(attribute);
      std::vector<T> values(std::max<std::uint64_t>(length, 1));
      const herr_t   status = H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
      H5Dclose(set);
      if (status < 0)
        throw RunError("checkpoint '" + path + "': cannot read '" + name + "'");
      values.resize(length);
      return values;
    }

    template <typename T>
    void write_attribute(hid_t file, const char *name, hid_t type, const T &value)
    {
      const hid_t space = H5Screate(H5S_SCALAR);
      const hid_t a     = H5Acreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, type, &value);
      H5Aclose(a);
      H5Sclose(space);
    }

    template <typename T>
    T read_attribute(hid_t file, const std::string &path, const char *name, hid_t type)
    {
      T           value{};
      const hid_t a = H5Aopen(file, name, H5P_DEFAULT);
      if (a < 0 || H5Aread(a, type, &value) < 0)
        throw RunError("checkpoint '" + path + "' has no attribute '" + std::string(name) + "'");
      H5Aclose(a);
      return value;
    }
  } // namespace

  std::string checkpoint_folder(const std::string &output_dir)
  {
    return output_dir + "/checkpoint";
  }

  CheckpointWriter::CheckpointWriter(MPI_Comm comm, const std::string &folder, const std::string &participant,
                                     unsigned long step, double time)
    : comm(comm)
    , folder(folder)
    , participant(participant)
    , step_(step)
    , time(time)
  {
    MPI_Comm_rank(comm, &rank);
    final_name = folder + "/" + file_name(participant, step);
    partial    = final_name + ".partial";
  }

  CheckpointWriter::~CheckpointWriter()
  {
    if (handle >= 0) // commit() failed half-way
    {
      H5Fclose(handle);
      if (rank == 0)
        std::remove(partial.c_str());
    }
  }

  void CheckpointWriter::add(const std::string &name, const std::vector<double> &values)
  {
    add_slab(name, H5T_NATIVE_DOUBLE, values.size(), false, values.data(), sizeof(double));
  }

  void CheckpointWriter::add_bytes(const std::string &name, const void *data, std::size_t bytes)
  {
    add_slab(name, H5T_NATIVE_UCHAR, bytes, false, data, 1);
  }

  void CheckpointWriter::add_field(const std::string &name, const std::vector<std::uint64_t> &ids,
                                   const std::vector<double> &values, unsigned int components)
  {
    if (values.size() != ids.size() * components)
      throw RunError("checkpoint field '" + name + "': " + std::to_string(values.size()) + " values for " +
                     std::to_string(ids.size()) + " ids of " + std::to_string(components) + " components");
    add_slab(name + ".ids", H5T_NATIVE_UINT64, ids.size(), true, ids.data(), sizeof(std::uint64_t));
    add_slab(name, H5T_NATIVE_DOUBLE, values.size(), true, values.data(), sizeof(double));
  }

  void CheckpointWriter::add_slab(const std::string &name, long long type, std::uint64_t count, bool distributed,
                                  const void *data, std::size_t element_size)
  {
    // Values every rank holds are written by the root; the ranks' parts of a field get their
    // offsets at commit(), in one reduction for all fields.
    if (!distributed && rank != 0)
      slabs.push_back({name, type, count, 0, 0, {}, false});
    else
    {
      const auto *first = static_cast<const unsigned char *>(data);
      slabs.push_back(
        {name, type, count, 0, count, std::vector<unsigned char>(first, first + count * element_size), distributed});
    }
  }

  void CheckpointWriter::place_distributed_slabs()
  {
    std::vector<unsigned long long> mine, before, total;
    for (const Slab &s : slabs)
      if (s.distributed)
        mine.push_back(s.count);
    before.assign(mine.size(), 0);
    total.assign(mine.size(), 0);
    MPI_Exscan(mine.data(), before.data(), int(mine.size()), MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
    MPI_Allreduce(mine.data(), total.data(), int(mine.size()), MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
    std::size_t k = 0;
    for (Slab &s : slabs)
      if (s.distributed)
      {
        s.offset = rank == 0 ? 0 : before[k];
        s.total  = total[k++];
      }
  }

  void CheckpointWriter::commit(bool remove_older, MPI_Comm on)
  {
    if (on != MPI_COMM_NULL)
      comm = on;
    if (rank == 0)
      fs::create_directories(folder);
    MPI_Barrier(comm);
    place_distributed_slabs();
    handle = open_file(partial, comm, true);
    write_attribute(handle, "step", H5T_NATIVE_ULONG, step_);
    write_attribute(handle, "time", H5T_NATIVE_DOUBLE, time);
    for (const Slab &s : slabs)
      write_slab(handle, s.name, s.type, s.total, s.offset, s.count, s.data.data());
    H5Fflush(handle, H5F_SCOPE_GLOBAL);
    H5Fclose(handle);
    handle = -1;
    MPI_Barrier(comm); // every rank's part is on disk before the file gets its final name
    if (rank == 0)
    {
      fs::rename(partial, final_name);
      auto steps = complete_steps(folder, participant);
      while (remove_older && steps.size() > 2)
      {
        fs::remove(steps.begin()->second);
        steps.erase(steps.begin());
      }
    }
    MPI_Barrier(comm);
    committed_ = true;
  }

  void HeldCheckpoints::end_of_step(std::unique_ptr<CheckpointWriter> state, bool due)
  {
    if (due)
      state->commit();
    older = std::move(newer);
    newer = std::move(state);
  }

  std::vector<unsigned long> HeldCheckpoints::write_at_failure(MPI_Comm comm)
  {
    std::vector<unsigned long> written;
    for (CheckpointWriter *state : {older.get(), newer.get()})
      if (state && !state->committed())
      {
        state->commit(false, comm);
        written.push_back(state->step());
      }
    return written;
  }

  void remove_checkpoints_after(const std::string &folder, const std::string &participant, unsigned long step)
  {
    for (const auto &[s, path] : complete_steps(folder, participant))
      if (s > step)
        fs::remove(path);
  }

  std::optional<unsigned long> CheckpointReader::last_common_step(const std::string              &folder,
                                                                   const std::vector<std::string> &participants)
  {
    std::optional<std::set<unsigned long>> common;
    for (const std::string &p : participants)
    {
      std::set<unsigned long> steps;
      for (const auto &[step, path] : complete_steps(folder, p))
        steps.insert(step);
      if (common)
      {
        std::set<unsigned long> both;
        std::set_intersection(common->begin(), common->end(), steps.begin(), steps.end(),
                              std::inserter(both, both.begin()));
        common = both;
      }
      else
        common = steps;
    }
    if (!common || common->empty())
      return std::nullopt;
    return *common->rbegin();
  }

  CheckpointReader::CheckpointReader(MPI_Comm comm, const std::string &folder, const std::string &participant,
                                     unsigned long step)
    : path(folder + "/" + file_name(participant, step))
  {
    if (!fs::exists(path))
      throw RunError("checkpoint '" + path + "' does not exist");
    handle  = open_file(path, comm, false);
    step_ = read_attribute<unsigned long>(handle, path, "step", H5T_NATIVE_ULONG);
    time_ = read_attribute<double>(handle, path, "time", H5T_NATIVE_DOUBLE);
  }

  CheckpointReader::~CheckpointReader()
  {
    if (handle >= 0)
      H5Fclose(handle);
  }

  std::vector<double> CheckpointReader::get(const std::string &name) const
  {
    return read_all<double>(handle, path, name, H5T_NATIVE_DOUBLE);
  }

  std::vector<unsigned char> CheckpointReader::get_bytes(const std::string &name) const
  {
    return read_all<unsigned char>(handle, path, name, H5T_NATIVE_UCHAR);
  }

  void CheckpointReader::fail(const std::string &name, const std::string &what) const
  {
    throw RunError("checkpoint '" + path + "': '" + name + "' " + what);
  }

  std::vector<double> CheckpointReader::get_field(const std::string &name, const std::vector<std::uint64_t> &ids,
                                                  unsigned int components) const
  {
    // Restart only: every rank reads the whole field once and keeps its own entries.
    const auto stored_ids = read_all<std::uint64_t>(handle, path, name + ".ids", H5T_NATIVE_UINT64);
    const auto stored     = read_all<double>(handle, path, name, H5T_NATIVE_DOUBLE);
    if (stored.size() != stored_ids.size() * components)
      fail(name, "has " + std::to_string(stored.size()) + " values for " + std::to_string(stored_ids.size()) +
                   " ids, not " + std::to_string(components) + " components each");
    std::vector<std::size_t> order(stored_ids.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return stored_ids[a] < stored_ids[b]; });
    std::vector<double> values;
    values.reserve(ids.size() * components);
    for (const std::uint64_t id : ids)
    {
      const auto it = std::lower_bound(order.begin(), order.end(), id,
                                       [&](std::size_t k, std::uint64_t x) { return stored_ids[k] < x; });
      if (it == order.end() || stored_ids[*it] != id)
        fail(name, "has no entry for global id " + std::to_string(id) + " (another mesh?)");
      values.insert(values.end(), stored.begin() + *it * components, stored.begin() + (*it + 1) * components);
    }
    return values;
  }
} // namespace heart
