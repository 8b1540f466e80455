#include "schema.h"

#include "job.h"

#include <fstream>
#include <iomanip>
#include <sstream>

namespace heart::coupling
{
  std::string ChannelSpec::describe() const
  {
    std::ostringstream s;
    s << "'" << name << "' " << (is_scalar() ? "scalar" : "on mesh '" + mesh + "'") << " x"
      << components << ", " << producer << " -> " << consumer << ", " << phase;
    return s.str();
  }

  bool ChannelSpec::operator==(const ChannelSpec &o) const
  {
    return name == o.name && mesh == o.mesh && components == o.components &&
           producer == o.producer && consumer == o.consumer && phase == o.phase;
  }

  std::string Handshake::serialize() const
  {
    // One item per line, fields separated by tabs (names never hold tabs or newlines).
    std::ostringstream s;
    s << std::setprecision(17) << protocol_version << "\n"
      << participant << "\n"
      << scene_hash << "\n"
      << time_step << "\n"
      << start_time << "\n"
      << n_steps << "\n"
      << channels.size() << "\n";
    for (const auto &c : channels)
      s << c.name << "\t" << c.mesh << "\t" << c.components << "\t" << c.producer << "\t"
        << c.consumer << "\t" << c.phase << "\n";
    s << scene_file << "\n";
    return s.str();
  }

  Handshake Handshake::parse(const std::string &text)
  {
    std::istringstream s(text);
    Handshake          h;
    std::size_t        n = 0;
    std::string        line;
    s >> h.protocol_version;
    std::getline(s, line);
    std::getline(s, h.participant);
    s >> h.scene_hash >> h.time_step >> h.start_time >> h.n_steps >> n;
    std::getline(s, line);
    for (std::size_t i = 0; i < n && std::getline(s, line); ++i)
      {
        std::istringstream fields(line);
        ChannelSpec        c;
        std::string        components;
        std::getline(fields, c.name, '\t');
        std::getline(fields, c.mesh, '\t');
        std::getline(fields, components, '\t');
        std::getline(fields, c.producer, '\t');
        std::getline(fields, c.consumer, '\t');
        std::getline(fields, c.phase, '\t');
        c.components = unsigned(std::stoul(components));
        h.channels.push_back(c);
      }
    std::getline(s, h.scene_file);
    return h;
  }

  std::vector<std::string> Handshake::differences(const Handshake &theirs) const
  {
    std::vector<std::string> diff;
    const auto               item = [&](const std::string &what, const auto &mine,
                              const auto &other) {
      if (mine != other)
        {
          std::ostringstream s;
          s << std::setprecision(17) << what << ": " << mine << " (" << participant << ") vs "
            << other << " (" << theirs.participant << ")";
          diff.push_back(s.str());
        }
    };
    item("protocol version", protocol_version, theirs.protocol_version);
    item("scene hash", scene_hash, theirs.scene_hash);
    if (scene_hash != theirs.scene_hash)
      item("scene file", scene_file, theirs.scene_file);
    item("time step [s]", time_step, theirs.time_step);
    item("start time [s]", start_time, theirs.start_time);
    item("number of steps", n_steps, theirs.n_steps);

    const auto shared = [&](const ChannelSpec &c) {
      return (c.producer == participant && c.consumer == theirs.participant) ||
             (c.producer == theirs.participant && c.consumer == participant);
    };
    const auto find = [](const std::vector<ChannelSpec> &list, const std::string &name) {
      for (const auto &c : list)
        if (c.name == name)
          return &c;
      return static_cast<const ChannelSpec *>(nullptr);
    };
    for (const auto &c : channels)
      if (shared(c))
        {
          const ChannelSpec *o = find(theirs.channels, c.name);
          if (!o)
            diff.push_back("channel " + c.describe() + ": declared by " + participant +
                           ", not by " + theirs.participant);
          else if (!(*o == c))
            diff.push_back("channel '" + c.name + "': " + c.describe() + " (" + participant +
                           ") vs " + o->describe() + " (" + theirs.participant + ")");
        }
    for (const auto &o : theirs.channels)
      if (shared(o) && !find(channels, o.name))
        diff.push_back("channel " + o.describe() + ": declared by " + theirs.participant +
                       ", not by " + participant);
    return diff;
  }

  std::uint64_t hash_file(const std::string &path)
  {
    std::ifstream in(path, std::ios::binary);
    // An unreadable file would hash as an empty one, and the handshake would report a mismatch
    // of hashes instead of the missing file.
    if (!in)
      throw CouplingError(exit_bad_input, path + ": cannot read the scene file to hash it for the handshake (was "
                                          "it removed or moved after the launch started?)");
    std::uint64_t     h = 1469598103934665603ull;
    std::vector<char> block(1 << 16);
    while (in.read(block.data(), std::streamsize(block.size())) || in.gcount() > 0)
      {
        for (std::streamsize i = 0; i < in.gcount(); ++i)
          {
            h ^= static_cast<unsigned char>(block[i]);
            h *= 1099511628211ull;
          }
        if (!in)
          break;
      }
    return h;
  }
} // namespace heart::coupling
