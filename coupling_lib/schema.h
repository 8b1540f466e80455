#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace heart::coupling
{
  /// A field that crosses between two participants.
  struct ChannelSpec
  {
    std::string  name;
    std::string  mesh;           ///< coupling mesh; empty for a scalar (0D) channel
    unsigned int components = 1; ///< per vertex, or number of scalars
    std::string  producer, consumer;
    std::string  phase;          ///< when in the step it is sent (docs/architecture.md, the staggered step)

    bool        is_scalar() const { return mesh.empty(); }
    std::string describe() const;
    bool        operator==(const ChannelSpec &o) const;
  };

  /// What two participants agree on before the first step.
  struct Handshake
  {
    static constexpr int protocol = 1;

    int                      protocol_version = protocol;
    std::string              participant;
    std::uint64_t            scene_hash = 0;
    double                   time_step = 0, start_time = 0;
    long                     n_steps = 0;
    std::vector<ChannelSpec> channels;
    std::string              scene_file; ///< named when the scene hashes differ

    std::string      serialize() const;
    static Handshake parse(const std::string &text);

    /// Every item that differs from `theirs`, as "item: mine (me) vs theirs (them)"; only
    /// channels that involve both participants count.
    std::vector<std::string> differences(const Handshake &theirs) const;
  };

  /// FNV-1a hash of a file's bytes (the scene identity checked in the handshake).
  std::uint64_t hash_file(const std::string &path);
} // namespace heart::coupling
