#pragma once

#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace heart
{
  /// The state of one program at the end of one time step, written so that a run can be
  /// continued from it (docs/reliability.md). One HDF5 file per program and step,
  /// <output>/checkpoint/<participant>.step<n>.h5, written collectively by the program's ranks.
  /// The datasets are gathered in memory and written by commit(), under a temporary name that
  /// is renamed when complete: a run that dies while writing leaves the previous checkpoint as
  /// the last complete one.
  class CheckpointWriter
  {
  public:
    CheckpointWriter(MPI_Comm comm, const std::string &folder, const std::string &participant,
                     unsigned long step, double time);
    /// A commit() that failed half-way leaves no partial file.
    ~CheckpointWriter();
    CheckpointWriter(const CheckpointWriter &) = delete;
    CheckpointWriter &operator=(const CheckpointWriter &) = delete;

    /// Values every rank holds alike; written once.
    void add(const std::string &name, const std::vector<double> &values);
    /// A plain struct (or array of them) every rank holds alike, stored byte for byte: the
    /// restart of the same build continues bitwise.
    template <typename T>
    void add_record(const std::string &name, const std::vector<T> &records)
    {
      static_assert(std::is_trivially_copyable_v<T>);
      add_bytes(name, records.data(), records.size() * sizeof(T));
    }
    /// A field distributed over the ranks: each rank gives its own entries, by global id, with
    /// `components` values each. Any rank count can read it back.
    void add_field(const std::string &name, const std::vector<std::uint64_t> &ids,
                   const std::vector<double> &values, unsigned int components);
    /// Writes the file and makes it the newest complete checkpoint (collective); with
    /// `remove_older`, only the two newest of the participant are kept. `on` replaces the
    /// writer's communicator for this write (a failure writes on a duplicate).
    void commit(bool remove_older = true, MPI_Comm on = MPI_COMM_NULL);

    unsigned long step() const { return step_; }
    bool          committed() const { return committed_; }

  private:
    /// This rank's `count` elements at `offset` of a dataset of `total`.
    struct Slab
    {
      std::string                name;
      long long                  type; // hid_t
      std::uint64_t              total, offset, count;
      std::vector<unsigned char> data;
      bool                       distributed; ///< a field, each rank its part
    };
    void add_bytes(const std::string &name, const void *data, std::size_t bytes);
    /// `count` elements: this rank's part of a distributed dataset, or all of one every rank
    /// holds alike.
    void add_slab(const std::string &name, long long type, std::uint64_t count, bool distributed, const void *data,
                  std::size_t element_size);
    /// The offsets and totals of the distributed datasets (collective).
    void place_distributed_slabs();

    MPI_Comm          comm;
    int               rank = 0;
    std::string       folder, participant, partial, final_name;
    unsigned long     step_;
    double            time;
    std::vector<Slab> slabs;
    long long         handle    = -1; // hid_t
    bool              committed_ = false;
  };

  /// A program's state at the end of its last two steps, held in memory. The coupled programs
  /// of a staggered step are at most one step apart, so when a run fails, every program that
  /// can writes both, and the run continues from the last step all of them completed rather
  /// than from the last periodic checkpoint.
  class HeldCheckpoints
  {
  public:
    /// The state at the end of a step; committed at once when `due` (Output/Checkpoint every).
    void end_of_step(std::unique_ptr<CheckpointWriter> state, bool due);
    /// Commits the held states not yet on disk, keeping the older checkpoints (collective
    /// over `comm`, a duplicate of the program's communicator: on that one, a rank stopped
    /// in a wait may have a collective started that another has not). The older of the two
    /// may be the one a partner a step behind needs. Returns their steps.
    std::vector<unsigned long> write_at_failure(MPI_Comm comm);
    /// No step has ended yet (a failure in the set-up).
    bool empty() const { return !newer; }

  private:
    std::unique_ptr<CheckpointWriter> older, newer;
  };

  /// Removes the participant's checkpoints after `step` (a restart from `step` makes them
  /// stale: a failed run's own, one step ahead of a partner's).
  void remove_checkpoints_after(const std::string &folder, const std::string &participant, unsigned long step);

  class CheckpointReader
  {
  public:
    /// The newest step of which every participant has a complete checkpoint in `folder`.
    static std::optional<unsigned long> last_common_step(const std::string              &folder,
                                                         const std::vector<std::string> &participants);

    /// Throws RunError naming the file when it is missing or unreadable.
    CheckpointReader(MPI_Comm comm, const std::string &folder, const std::string &participant,
                     unsigned long step);
    ~CheckpointReader();
    CheckpointReader(const CheckpointReader &) = delete;
    CheckpointReader &operator=(const CheckpointReader &) = delete;

    unsigned long step() const { return step_; }
    double        time() const { return time_; }
    const std::string &file() const { return path; }

    std::vector<double> get(const std::string &name) const;
    template <typename T>
    std::vector<T> get_records(const std::string &name) const
    {
      static_assert(std::is_trivially_copyable_v<T>);
      const std::vector<unsigned char> bytes = get_bytes(name);
      if (bytes.size() % sizeof(T) != 0)
        fail(name, "holds " + std::to_string(bytes.size()) + " bytes, not records of " + std::to_string(sizeof(T)));
      std::vector<T> records(bytes.size() / sizeof(T));
      if (!bytes.empty())
        std::memcpy(static_cast<void *>(records.data()), bytes.data(), bytes.size());
      return records;
    }
    /// One record stored by add_record(), copied into `into` (which need not be default-constructible).
    template <typename T>
    void get_record(const std::string &name, T &into) const
    {
      static_assert(std::is_trivially_copyable_v<T>);
      const std::vector<unsigned char> bytes = get_bytes(name);
      if (bytes.size() != sizeof(T))
        fail(name, "holds " + std::to_string(bytes.size()) + " bytes, not one record of " + std::to_string(sizeof(T)));
      std::memcpy(static_cast<void *>(&into), bytes.data(), sizeof(T));
    }
    /// The values of the given global ids, `components` each; throws if one is missing.
    /// Collective over the reader's communicator: each rank reads a slice of the file and the
    /// entries travel to the ranks that ask for them, so a rank's memory follows its own part.
    std::vector<double> get_field(const std::string &name, const std::vector<std::uint64_t> &ids,
                                  unsigned int components) const;

  private:
    std::vector<unsigned char> get_bytes(const std::string &name) const;
    [[noreturn]] void fail(const std::string &name, const std::string &what) const;

    std::string   path;
    MPI_Comm      comm;
    long long     handle = -1; // hid_t
    unsigned long step_ = 0;
    double        time_ = 0;
  };

  /// A time loop's Newton and Krylov iterations and its preconditioner set-ups, which a
  /// restarted run carries on from its checkpoint.
  struct SolverCounts
  {
    unsigned long newton = 0, krylov = 0;
    unsigned int  earlier_setups = 0; ///< the set-ups before the restart

    /// The set-ups of the whole run, from the solver's count in this one.
    unsigned int setups(unsigned int this_run) const { return earlier_setups + this_run; }
    void         save(CheckpointWriter &out, const std::string &name, unsigned int this_run) const
    {
      out.add(name, {double(newton), double(krylov), double(setups(this_run))});
    }
    void restore(const CheckpointReader &in, const std::string &name)
    {
      const std::vector<double> counts = in.get(name);
      newton                           = (unsigned long)counts.at(0);
      krylov                           = (unsigned long)counts.at(1);
      earlier_setups                   = unsigned(counts.at(2));
    }
  };

  /// <output>/checkpoint
  std::string checkpoint_folder(const std::string &output_dir);
} // namespace heart
