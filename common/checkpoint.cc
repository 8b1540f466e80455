#include "checkpoint.h"

#include "errors.h"
#include "parallel_hdf5.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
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

    /// The length of a 1D dataset, as its writer recorded it.
    std::uint64_t stored_length(hid_t file, const std::string &path, const std::string &name)
    {
      const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
      if (set < 0)
        throw RunError("checkpoint '" + path + "' has no '" + name + "' (written by another version?)");
      std::uint64_t length    = 0;
      const hid_t   attribute = H5Aopen(set, "length", H5P_DEFAULT);
      H5Aread(attribute, H5T_NATIVE_UINT64, &length);
      H5Aclose(attribute);
      H5Dclose(set);
      return length;
    }

    /// The rank where a stored entry and its requests meet. The ids are structured (a P1
    /// scalar field's are multiples of one stride), so they are mixed first (the splitmix64
    /// finaliser) to spread over every rank.
    int meeting_rank(std::uint64_t id, int size)
    {
      id ^= id >> 30;
      id *= 0xbf58476d1ce4e5b9ULL;
      id ^= id >> 27;
      id *= 0x94d049bb133111ebULL;
      id ^= id >> 31;
      return int(id % std::uint64_t(size));
    }

    /// Elements [offset, offset + count) of a 1D dataset. Collective: every rank of the file
    /// calls it, possibly with count 0; independent: any rank alone.
    template <typename T>
    std::vector<T> read_slab(hid_t file, const std::string &path, const std::string &name, hid_t type,
                             std::uint64_t offset, std::uint64_t count, bool collective = true)
    {
      const hid_t set   = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
      const hid_t space = H5Dget_space(set);
      hsize_t     start = offset, n = count;
      if (count > 0)
        H5Sselect_hyperslab(space, H5S_SELECT_SET, &start, nullptr, &n, nullptr);
      else
        H5Sselect_none(space);
      hsize_t     one    = std::max<hsize_t>(n, 1);
      const hid_t memory = H5Screate_simple(1, &one, nullptr);
      if (count == 0)
        H5Sselect_none(memory);
      const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
      H5Pset_dxpl_mpio(transfer, collective ? H5FD_MPIO_COLLECTIVE : H5FD_MPIO_INDEPENDENT);
      std::vector<T> values(one);
      const herr_t   status = H5Dread(set, type, memory, space, transfer, values.data());
      H5Pclose(transfer);
      H5Sclose(memory);
      H5Sclose(space);
      H5Dclose(set);
      if (status < 0)
        throw RunError("checkpoint '" + path + "': cannot read '" + name + "'");
      values.resize(count);
      return values;
    }

    /// The whole dataset, read by this rank alone.
    template <typename T>
    std::vector<T> read_all(hid_t file, const std::string &path, const std::string &name, hid_t type)
    {
      return read_slab<T>(file, path, name, type, 0, stored_length(file, path, name), false);
    }

    /// MPI_Alltoallv of `send`, which holds counts[r] elements for rank r in rank order;
    /// returns what the ranks sent here, in rank order, and their counts.
    template <typename T>
    std::vector<T> exchange(MPI_Comm comm, const std::vector<T> &send, const std::vector<int> &counts,
                            std::vector<int> &received_counts, MPI_Datatype type)
    {
      const int size = int(counts.size());
      received_counts.assign(size, 0);
      MPI_Alltoall(counts.data(), 1, MPI_INT, received_counts.data(), 1, MPI_INT, comm);
      std::vector<int> send_offsets(size, 0), receive_offsets(size, 0);
      for (int r = 1; r < size; ++r)
      {
        send_offsets[r]    = send_offsets[r - 1] + counts[r - 1];
        receive_offsets[r] = receive_offsets[r - 1] + received_counts[r - 1];
      }
      std::vector<T> received(std::size_t(receive_offsets[size - 1] + received_counts[size - 1]));
      MPI_Alltoallv(send.data(), counts.data(), send_offsets.data(), type, received.data(), received_counts.data(),
                    receive_offsets.data(), type, comm);
      return received;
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
    , comm(comm)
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
    // Partitioned: rank r reads the r-th slice of the stored entries, and both the stored
    // entries and the requests meet at the id's meeting rank, which answers the requests. No rank holds
    // more than its slice and its own entries, whatever the writer's rank count.
    const std::uint64_t length = stored_length(handle, path, name + ".ids");
    if (stored_length(handle, path, name) != length * components)
      fail(name, "has " + std::to_string(stored_length(handle, path, name)) + " values for " + std::to_string(length) +
                   " ids, not " + std::to_string(components) + " components each");
    int rank, size;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    const std::uint64_t        first = length * rank / size, count = length * (rank + 1) / size - first;
    std::vector<std::uint64_t> stored_ids;
    std::vector<double>        stored;
    std::string                unread;
    try
    {
      stored_ids = read_slab<std::uint64_t>(handle, path, name + ".ids", H5T_NATIVE_UINT64, first, count);
      stored     = read_slab<double>(handle, path, name, H5T_NATIVE_DOUBLE, first * components, count * components);
    }
    catch (const RunError &e)
    {
      unread = e.what();
    }
    // A rank that could not read its slice stops every rank here, not in the exchanges below.
    int failed = !unread.empty();
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, comm);
    if (failed)
      throw RunError(unread.empty() ? "checkpoint '" + path + "': another rank cannot read '" + name + "'" : unread);

    // The stored entries to their meeting ranks.
    std::vector<std::vector<std::size_t>> to(size);
    for (std::size_t i = 0; i < stored_ids.size(); ++i)
      to[meeting_rank(stored_ids[i], size)].push_back(i);
    std::vector<int>           counts(size), value_counts(size), received, received_values;
    std::vector<std::uint64_t> send_ids;
    std::vector<double>        send_values;
    for (int r = 0; r < size; ++r)
    {
      counts[r]       = int(to[r].size());
      value_counts[r] = int(to[r].size() * components);
      for (const std::size_t i : to[r])
      {
        send_ids.push_back(stored_ids[i]);
        send_values.insert(send_values.end(), stored.begin() + i * components, stored.begin() + (i + 1) * components);
      }
    }
    const auto met_ids    = exchange(comm, send_ids, counts, received, MPI_UINT64_T);
    const auto met_values = exchange(comm, send_values, value_counts, received_values, MPI_DOUBLE);
    std::vector<std::size_t> order(met_ids.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return met_ids[a] < met_ids[b]; });

    // The requests to the same ranks, answered there, and the answers back in request order.
    std::vector<std::vector<std::size_t>> asked(size);
    for (std::size_t i = 0; i < ids.size(); ++i)
      asked[meeting_rank(ids[i], size)].push_back(i);
    std::vector<std::uint64_t> requests;
    for (int r = 0; r < size; ++r)
    {
      counts[r] = int(asked[r].size());
      for (const std::size_t i : asked[r])
        requests.push_back(ids[i]);
    }
    const auto          requested = exchange(comm, requests, counts, received, MPI_UINT64_T);
    std::vector<double> answers;
    std::uint64_t       missing = std::numeric_limits<std::uint64_t>::max();
    for (const std::uint64_t id : requested)
    {
      const auto it = std::lower_bound(order.begin(), order.end(), id,
                                       [&](std::size_t k, std::uint64_t x) { return met_ids[k] < x; });
      const bool found = it != order.end() && met_ids[*it] == id;
      if (!found)
        missing = std::min(missing, id);
      for (unsigned int c = 0; c < components; ++c)
        answers.push_back(found ? met_values[*it * components + c] : 0.0);
    }
    MPI_Allreduce(MPI_IN_PLACE, &missing, 1, MPI_UINT64_T, MPI_MIN, comm);
    if (missing != std::numeric_limits<std::uint64_t>::max())
      fail(name, "has no entry for global id " + std::to_string(missing) + " (another mesh?)");
    for (int &c : received)
      c *= int(components);
    const auto back = exchange(comm, answers, received, value_counts, MPI_DOUBLE);
    std::vector<double> values(ids.size() * components);
    std::size_t         k = 0;
    for (int r = 0; r < size; ++r)
      for (const std::size_t i : asked[r])
      {
        std::copy(back.begin() + k, back.begin() + k + components, values.begin() + i * components);
        k += components;
      }
    return values;
  }
} // namespace heart
