#include "csv_writer.h"

#include "checkpoint.h"

#include "errors.h"

#include <cstring>
#include <unistd.h>
#include <filesystem>

namespace heart
{
  CsvWriter::CsvWriter(const std::string &path, const std::vector<Column> &columns)
    : path(path)
    , n_columns(columns.size())
    , last_flush(std::chrono::steady_clock::now())
  {
    open("w");
    std::string header;
    for (std::size_t i = 0; i < columns.size(); ++i)
      {
        header += (i ? "," : "") + columns[i].name;
        if (!columns[i].unit.empty())
          header += " [" + columns[i].unit + "]";
      }
    buffer = header + "\n";
    flush();
  }

  CsvWriter::CsvWriter(const std::string &path, const std::vector<Column> &columns, std::uint64_t bytes)
    : path(path)
    , n_columns(columns.size())
    , last_flush(std::chrono::steady_clock::now())
  {
    std::error_code error;
    if (std::filesystem::file_size(path, error) < bytes || error)
      throw RunError("cannot continue '" + path + "': it is shorter than the " + std::to_string(bytes) +
                     " bytes it had at the checkpoint");
    std::filesystem::resize_file(path, bytes);
    whole_bytes = bytes;
    open("a");
    std::fseek(file, 0, SEEK_END);
  }

  void CsvWriter::open(const char *mode)
  {
    file = std::fopen(path.c_str(), mode);
    if (file == nullptr)
      throw RunError("cannot open '" + path + "' for writing: " + std::strerror(errno));
    // Unbuffered: each flush() is one write() of whole lines.
    std::setvbuf(file, nullptr, _IONBF, 0);
  }

  CsvWriter::~CsvWriter()
  {
    try
      {
        flush();
      }
    catch (const std::exception &)
      {
        // Already unwinding or at the end: the rows written so far stay in the file.
      }
    std::fclose(file);
  }

  void CsvWriter::write_row(const std::vector<double> &values)
  {
    if (values.size() != n_columns)
      throw RunError(path + ": row of " + std::to_string(values.size()) + " values for " +
                     std::to_string(n_columns) + " columns");
    char number[32];
    for (std::size_t i = 0; i < values.size(); ++i)
      {
        std::snprintf(number, sizeof number, i ? ",%.10g" : "%.10g", values[i]);
        buffer += number;
      }
    buffer += '\n';
    const auto now = std::chrono::steady_clock::now();
    if (buffer.size() > (1u << 16) || now - last_flush > std::chrono::seconds(1))
      flush();
  }

  void CsvWriter::flush()
  {
    if (!buffer.empty())
      {
        const std::size_t size    = buffer.size();
        const std::size_t written = std::fwrite(buffer.data(), 1, size, file);
        buffer.clear();
        if (written != size)
          {
            const int error = errno;
            // A full disk takes part of the rows: cut the file back to its last whole line.
            if (ftruncate(fileno(file), off_t(whole_bytes)) == 0)
              std::fseek(file, 0, SEEK_END);
            throw RunError("cannot write to '" + path + "': " + std::strerror(error) +
                           " (the file keeps its rows up to the last whole line)");
          }
        whole_bytes += size;
      }
    std::fflush(file);
    last_flush = std::chrono::steady_clock::now();
  }

  std::uint64_t CsvWriter::size()
  {
    flush();
    const long at = std::ftell(file);
    if (at < 0)
      throw RunError("cannot tell the size of '" + path + "': " + std::strerror(errno));
    return std::uint64_t(at);
  }

  std::unique_ptr<CsvWriter> open_csv(const std::string &dir, const std::string &name,
                                      const std::vector<CsvWriter::Column> &columns, const CheckpointReader *restart)
  {
    const std::string path = dir + "/" + name;
    return restart ? std::make_unique<CsvWriter>(path, columns, std::uint64_t(restart->get(name + " bytes").at(0)))
                   : std::make_unique<CsvWriter>(path, columns);
  }

  void save_csv_size(CheckpointWriter &out, const std::string &name, CsvWriter *csv)
  {
    out.add(name + " bytes", {csv ? double(csv->size()) : 0.0});
  }
} // namespace heart
