// Checkpoints (common/checkpoint.h) and continued CSV files: on one rank and, through
// mpirun -np 2, a field written by two ranks and read back by one, by global id.
#include "checkpoint.h"
#include "csv_writer.h"
#include "errors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace
{
  namespace fs = std::filesystem;
  using heart::CheckpointReader;
  using heart::CheckpointWriter;

  /// A folder every rank of MPI_COMM_WORLD shares, removed at the end.
  struct SharedFolder
  {
    fs::path path;
    SharedFolder()
    {
      char name[] = "/tmp/heart_checkpoint_XXXXXX";
      int  rank;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      char buffer[sizeof name] = {};
      if (rank == 0)
      {
        std::copy(name, name + sizeof name, buffer);
        if (mkdtemp(buffer) == nullptr)
          throw std::runtime_error("cannot create a temporary folder");
      }
      MPI_Bcast(buffer, sizeof buffer, MPI_CHAR, 0, MPI_COMM_WORLD);
      path = buffer;
    }
    ~SharedFolder()
    {
      MPI_Barrier(MPI_COMM_WORLD);
      int rank;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      if (rank == 0)
        fs::remove_all(path);
    }
  };

  struct Record
  {
    int    beat;
    double value;
    bool   open;
  };

  TEST(Checkpoint, ValuesAndRecordsComeBackBitwise)
  {
    SharedFolder folder;
    const std::vector<double> values = {1.0 / 3, -0.0, 1e-300, 12345.678901234567};
    const std::vector<Record> records = {{1, 0.1, true}, {2, 0.2, false}};
    {
      CheckpointWriter out(MPI_COMM_WORLD, folder.path, "circulation", 42, 0.0084);
      out.add("state", values);
      out.add_record("beats", records);
      out.add_record("one", std::vector<Record>{{7, 0.7, true}});
      out.commit();
    }
    const CheckpointReader in(MPI_COMM_WORLD, folder.path, "circulation", 42);
    EXPECT_EQ(in.step(), 42u);
    EXPECT_EQ(in.time(), 0.0084);
    const std::vector<double> back = in.get("state");
    ASSERT_EQ(back.size(), values.size());
    for (std::size_t i = 0; i < values.size(); ++i)
      EXPECT_EQ(std::memcmp(&back[i], &values[i], sizeof(double)), 0) << i;
    const auto beats = in.get_records<Record>("beats");
    ASSERT_EQ(beats.size(), 2u);
    EXPECT_EQ(beats[1].beat, 2);
    EXPECT_EQ(beats[1].value, 0.2);
    Record one{};
    in.get_record("one", one);
    EXPECT_EQ(one.beat, 7);
    EXPECT_THROW(in.get("missing"), heart::RunError);
    EXPECT_THROW(in.get_record("beats", one), heart::RunError); // two records, not one
  }

  TEST(Checkpoint, AnUncommittedCheckpointIsNeverTheLastComplete)
  {
    SharedFolder folder;
    for (const unsigned long step : {10ul, 20ul, 30ul})
    {
      CheckpointWriter out(MPI_COMM_WORLD, folder.path, "ep", step, 0.1 * step);
      out.add("x", {double(step)});
      out.commit();
    }
    {
      CheckpointWriter dying(MPI_COMM_WORLD, folder.path, "ep", 40, 4.0);
      dying.add("x", {40.0});
    } // destroyed without commit(), as when the run fails while writing
    MPI_Barrier(MPI_COMM_WORLD);
    std::vector<std::string> names;
    for (const auto &entry : fs::directory_iterator(folder.path))
      names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"ep.step000000020.h5", "ep.step000000030.h5"}))
      << "the two newest complete ones are kept, the partial one is removed";
    EXPECT_EQ(CheckpointReader::last_common_step(folder.path, {"ep"}), 30ul);
    {
      CheckpointWriter other(MPI_COMM_WORLD, folder.path, "mechanics", 20, 2.0);
      other.commit();
    }
    EXPECT_EQ(CheckpointReader::last_common_step(folder.path, {"ep", "mechanics"}), 20ul);
    EXPECT_FALSE(CheckpointReader::last_common_step(folder.path, {"ep", "ale"}).has_value());
    EXPECT_THROW(CheckpointReader(MPI_COMM_WORLD, folder.path, "ep", 10), heart::RunError);
  }

  TEST(Checkpoint, AFieldIsReadBackByGlobalIdOnAnyRankCount)
  {
    SharedFolder folder;
    int          rank, size;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    // Rank r owns ids r, r + size, ... of 0..9, two components each: (id, -id).
    std::vector<std::uint64_t> ids;
    std::vector<double>        values;
    for (std::uint64_t id = rank; id < 10; id += size)
    {
      ids.push_back(id);
      values.insert(values.end(), {double(id), -double(id)});
    }
    {
      CheckpointWriter out(MPI_COMM_WORLD, folder.path, "ep", 1, 0.0);
      out.add_field("V", ids, values, 2);
      out.commit();
    }
    if (rank == 0) // one rank reads what all wrote, in its own order
    {
      const CheckpointReader     in(MPI_COMM_SELF, folder.path, "ep", 1);
      const std::vector<double> back = in.get_field("V", {9, 0, 4}, 2);
      EXPECT_EQ(back, (std::vector<double>{9, -9, 0, -0.0, 4, -4}));
      EXPECT_THROW(in.get_field("V", {10}, 2), heart::RunError);
      EXPECT_THROW(in.get_field("V", {1}, 3), heart::RunError);
    }
  }

  TEST(Checkpoint, EveryRankReadsItsOwnEntriesOfAFieldTheOthersWroteWithRepeats)
  {
    // Two writers: all ranks, each a contiguous block of the ids 0..99 with every third id
    // twice (the cells' vertices of a field by cell vertex), and rank 0 alone, all of them in
    // reverse (another rank count). Every rank reads both on all ranks, asking for others'
    // ids in its own order, with repeats; the stored entries cross ranks to meet the requests.
    SharedFolder folder;
    int          rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    const auto entry = [](std::uint64_t id) { return std::vector<double>{double(id), 0.5 * double(id), -double(id)}; };
    const auto write = [&](MPI_Comm comm, const std::string &who, std::uint64_t first, std::uint64_t end, bool reverse) {
      std::vector<std::uint64_t> written;
      std::vector<double>        d;
      for (std::uint64_t k = first; k < end; ++k)
        for (std::uint64_t copy = 0; copy <= (k % 3 == 0); ++copy)
        {
          const std::uint64_t id = reverse ? 99 - k : k;
          written.push_back(id);
          const auto e = entry(id);
          d.insert(d.end(), e.begin(), e.end());
        }
      CheckpointWriter out(comm, folder.path, who, 4, 0.0);
      out.add_field("d", written, d, 3);
      out.commit();
    };
    write(MPI_COMM_WORLD, "mechanics", 100 * rank / size, 100 * (rank + 1) / size, false);
    if (rank == 0)
      write(MPI_COMM_SELF, "ale", 0, 100, true);
    MPI_Barrier(MPI_COMM_WORLD);
    std::vector<std::uint64_t> asked;
    for (std::uint64_t k = 0; k < 40; ++k)
      asked.push_back((97 * k + 13 * std::uint64_t(rank + 1)) % 100);
    asked.push_back(asked.front());
    for (const std::string who : {"mechanics", "ale"})
    {
      const CheckpointReader    in(MPI_COMM_WORLD, folder.path, who, 4);
      const std::vector<double> back = in.get_field("d", asked, 3);
      ASSERT_EQ(back.size(), 3 * asked.size());
      for (std::size_t i = 0; i < asked.size(); ++i)
        EXPECT_EQ((std::vector<double>(back.begin() + 3 * i, back.begin() + 3 * i + 3)), entry(asked[i]))
          << who << ", id " << asked[i];
    }
    // An id only one rank asks for and nobody wrote: every rank gets the error (none waits).
    const CheckpointReader in(MPI_COMM_WORLD, folder.path, "mechanics", 4);
    try
    {
      in.get_field("d", rank == size - 1 ? std::vector<std::uint64_t>{5, 123} : std::vector<std::uint64_t>{5}, 3);
      ADD_FAILURE() << "no error on rank " << rank;
    }
    catch (const heart::RunError &e)
    {
      EXPECT_NE(std::string(e.what()).find("no entry for global id 123"), std::string::npos) << e.what();
    }
  }

  /// The steps of `participant`'s complete checkpoints in `folder`, in order.
  std::vector<unsigned long> steps_on_disk(const fs::path &folder, const std::string &participant)
  {
    std::vector<unsigned long> steps;
    const std::string          prefix = participant + ".step";
    for (const auto &entry : fs::directory_iterator(folder))
    {
      const std::string name = entry.path().filename().string();
      if (name.rfind(prefix, 0) == 0 && entry.path().extension() == ".h5")
        steps.push_back(std::stoul(name.substr(prefix.size())));
    }
    std::sort(steps.begin(), steps.end());
    return steps;
  }

  TEST(HeldCheckpoints, AFailureWritesTheLastTwoStepsAndKeepsThePeriodicOnes)
  {
    SharedFolder          folder;
    heart::HeldCheckpoints held;
    // Steps 1..7 with a checkpoint due every 2 steps: on disk, the two newest periodic ones.
    for (unsigned long step = 1; step <= 7; ++step)
    {
      auto state = std::make_unique<CheckpointWriter>(MPI_COMM_WORLD, folder.path.string(), "ale", step, 0.1 * step);
      state->add("step", {double(step)});
      held.end_of_step(std::move(state), step % 2 == 0);
    }
    EXPECT_EQ(steps_on_disk(folder.path, "ale"), (std::vector<unsigned long>{4, 6}));
    // The run fails in step 8: steps 6 (already written) and 7 are held; 7 is added, and the
    // periodic ones stay for a partner that could write nothing.
    EXPECT_EQ(held.write_at_failure(MPI_COMM_WORLD), (std::vector<unsigned long>{7}));
    EXPECT_EQ(steps_on_disk(folder.path, "ale"), (std::vector<unsigned long>{4, 6, 7}));
    EXPECT_EQ(CheckpointReader(MPI_COMM_WORLD, folder.path, "ale", 7).get("step"), (std::vector<double>{7}));
    EXPECT_EQ(held.write_at_failure(MPI_COMM_WORLD), (std::vector<unsigned long>{})); // nothing twice
    // A partner one step behind, with only the periodic step 6: the run continues from 6, and
    // a restart from there drops the newer one, which the continued run writes again.
    auto partner = std::make_unique<CheckpointWriter>(MPI_COMM_WORLD, folder.path.string(), "ep", 6, 0.6);
    partner->commit();
    EXPECT_EQ(CheckpointReader::last_common_step(folder.path, {"ale", "ep"}), 6ul);
    int rank;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank == 0)
      heart::remove_checkpoints_after(folder.path, "ale", 6);
    MPI_Barrier(MPI_COMM_WORLD);
    EXPECT_EQ(steps_on_disk(folder.path, "ale"), (std::vector<unsigned long>{4, 6}));
  }

  TEST(HeldCheckpoints, AFailureWritesWhileARankHasACollectiveStartedThatTheOtherHasNot)
  {
    // A partner's failure notice reaches the ranks of a program in different waits: here rank
    // 1 waits in a broadcast from rank 0, which stopped before it. On the program's own
    // communicator the checkpoint's collectives would be matched with that broadcast.
    SharedFolder folder;
    MPI_Comm     program, failures;
    MPI_Comm_dup(MPI_COMM_WORLD, &program);
    MPI_Comm_dup(program, &failures);
    int rank, size;
    MPI_Comm_rank(program, &rank);
    MPI_Comm_size(program, &size);
    heart::HeldCheckpoints held;
    auto state = std::make_unique<CheckpointWriter>(program, folder.path.string(), "mechanics", 3, 0.3);
    state->add_field("d", {std::uint64_t(rank)}, {10.0 + rank}, 1);
    held.end_of_step(std::move(state), false);
    double      value   = 0;
    MPI_Request pending = MPI_REQUEST_NULL;
    if (rank == 1)
      MPI_Ibcast(&value, 1, MPI_DOUBLE, 0, program, &pending);
    EXPECT_EQ(held.write_at_failure(failures), (std::vector<unsigned long>{3}));
    std::vector<std::uint64_t> ids(size);
    std::vector<double>        expected(size);
    for (int r = 0; r < size; ++r)
      ids[r] = r, expected[r] = 10.0 + r;
    EXPECT_EQ(CheckpointReader(MPI_COMM_WORLD, folder.path, "mechanics", 3).get_field("d", ids, 1), expected);
    if (rank == 0 && size > 1)
      MPI_Ibcast(&value, 1, MPI_DOUBLE, 0, program, &pending);
    MPI_Wait(&pending, MPI_STATUS_IGNORE);
    MPI_Comm_free(&failures);
    MPI_Comm_free(&program);
  }

  TEST(CsvWriter, AContinuedFileDropsTheRowsAfterTheCheckpoint)
  {
    SharedFolder folder;
    int          rank;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank != 0)
      return;
    const std::string                          path = folder.path / "series.csv";
    const std::vector<heart::CsvWriter::Column> columns = {{"t", "s"}, {"p", "mmHg"}};
    std::uint64_t                              at_checkpoint;
    {
      heart::CsvWriter csv(path, columns);
      csv.write_row({0, 1});
      at_checkpoint = csv.size();
      csv.write_row({1, 2}); // after the checkpoint: rewritten by the continued run
    }
    {
      heart::CsvWriter csv(path, columns, at_checkpoint);
      csv.write_row({1, 3});
    }
    std::ifstream      in(path);
    std::ostringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), "t [s],p [mmHg]\n0,1\n1,3\n");
    EXPECT_THROW(heart::CsvWriter(path, columns, 1000), heart::RunError);
  }
} // namespace
