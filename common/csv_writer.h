#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace heart
{
  /// A time-series CSV file with units in the header ("t [s]"). Rows are buffered and
  /// written as whole lines at least once per second, so a killed run leaves a readable
  /// file that ends on a complete row.
  class CsvWriter
  {
  public:
    struct Column
    {
      std::string name;
      std::string unit;
    };

    CsvWriter(const std::string &path, const std::vector<Column> &columns);
    /// Continues a file written by an earlier run: its first `bytes` (the size at that run's
    /// checkpoint, rows after it are dropped) are kept and new rows follow.
    CsvWriter(const std::string &path, const std::vector<Column> &columns, std::uint64_t bytes);
    ~CsvWriter();
    CsvWriter(const CsvWriter &) = delete;
    CsvWriter &operator=(const CsvWriter &) = delete;

    /// Throws if the row length differs from the header.
    void write_row(const std::vector<double> &values);
    void flush();
    /// Bytes in the file after a flush(): where a restart continues.
    std::uint64_t size();

  private:
    void open(const char *mode);

    std::string                           path;
    std::FILE                            *file = nullptr;
    std::size_t                           n_columns;
    std::string                           buffer;
    std::uint64_t                         whole_bytes = 0; ///< file size after the last whole write
    std::chrono::steady_clock::time_point last_flush;
  };

  class CheckpointWriter;
  class CheckpointReader;

  /// <dir>/<name> (the root's; other ranks pass null to save_csv_size): a new file, or with
  /// `restart` the earlier run's, cut back to its size at that checkpoint and continued.
  std::unique_ptr<CsvWriter> open_csv(const std::string &dir, const std::string &name,
                                      const std::vector<CsvWriter::Column> &columns, const CheckpointReader *restart);
  /// The size of the file `name` into a checkpoint (collective; `csv` is null off the root).
  void save_csv_size(CheckpointWriter &out, const std::string &name, CsvWriter *csv);
} // namespace heart
