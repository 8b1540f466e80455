#include "coupling.h"

#include "recording.h"
#include "waiting.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace heart::coupling
{
  std::string describe(const ReplayDifference &d)
  {
    std::ostringstream s;
    s << std::scientific << std::setprecision(2) << "largest difference " << d.max_abs << " (relative " << d.max_rel
      << ")";
    return s.str();
  }

  namespace
  {
    constexpr int envelope_size      = 3; // channel tag, step, iteration
    constexpr int payload_tag_offset = 5000;

    /// The limit-cycle decisions in a recording: one scalar per beat end, as if circulation
    /// sent it to every program.
    ChannelSpec decision_stream(const std::string &participant)
    {
      return {"limit cycle stop", "", 1, "circulation", participant, "beat end"};
    }

    double now()
    {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
    }
  } // namespace

  struct Coupling::Partner
  {
    std::string name, executable;
    int         app         = -1;
    MPI_Comm    inter       = MPI_COMM_NULL;
    MPI_Comm    merged      = MPI_COMM_NULL; ///< for building plans only
    int         remote_size = 0;
    bool        low         = false; ///< this program is the lower application number
    int         low_size    = 0;
  };

  struct Coupling::Mesh : MeshView
  {
    std::string name;
  };

  struct Coupling::Channel
  {
    ChannelSpec                      spec;
    bool                             produce = false;
    Partner                         *partner = nullptr;
    Mesh                            *mesh    = nullptr;
    int                              tag     = 0;
    std::vector<int>                 peers;   ///< remote ranks this rank exchanges with
    std::vector<std::vector<int>>    indices; ///< per peer: local vertex indices
    /// Per peer: the envelope message (channel tag, step, iteration; scalar values
    /// follow it), then for vertex channels the values as a second message.
    std::vector<std::vector<double>> buffers, payloads;
    std::vector<MPI_Request>         requests, payload_requests;
    bool                             pending = false; ///< sends in flight / receives posted
    std::string                      what(long step, int iteration) const
    {
      return "channel '" + spec.name + "' " + (produce ? "to " : "from ") + partner->name +
             " (step " + std::to_string(step) + ", iteration " + std::to_string(iteration) + ")";
    }
  };

  Coupling::Coupling(const CouplingSettings &settings)
    : settings(settings)
    , job(Job::get())
  {}

  Coupling::~Coupling()
  {
    if (initialized && !finished)
      {
        // Unwinding after a failure: the job is about to be aborted, and MPI may still
        // write into posted receive buffers, read send buffers, or need every rank for a
        // collective HDF5 close. Leave all of it alive rather than free it under MPI.
        new std::vector<std::unique_ptr<Channel>>(std::move(channels));
        recording.release();
        replay.release();
        return;
      }
    for (auto &p : partners)
      {
        if (p->merged != MPI_COMM_NULL)
          MPI_Comm_free(&p->merged);
        if (p->inter != MPI_COMM_NULL)
          MPI_Comm_free(&p->inter);
      }
  }

  void Coupling::add_mesh(const std::string &name, std::vector<Point> vertices,
                          std::vector<char> owned, std::vector<long> global_ids,
                          double min_edge_length)
  {
    if (vertices.size() != owned.size() || vertices.size() != global_ids.size())
      throw CouplingError(exit_run_failure, "coupling mesh '" + name +
                                              "': coordinates, owned flags and ids differ in length");
    if (!(min_edge_length > 0))
      throw CouplingError(exit_run_failure, "coupling mesh '" + name + "': smallest edge length " +
                                              std::to_string(min_edge_length) + " is not positive");
    Mesh &m    = meshes[name];
    m.name     = name;
    m.points   = std::move(vertices);
    m.owned    = std::move(owned);
    m.ids      = std::move(global_ids);
    m.min_edge = min_edge_length;
  }

  void Coupling::add_channel(const ChannelSpec &spec)
  {
    if (spec.producer != settings.participant && spec.consumer != settings.participant)
      throw CouplingError(exit_run_failure, "channel " + spec.describe() + " does not involve " +
                                              settings.participant);
    auto c     = std::make_unique<Channel>();
    c->spec    = spec;
    c->produce = spec.producer == settings.participant;
    channels.push_back(std::move(c));
  }

  double Coupling::deadline() const
  {
    if (settings.deadline > 0)
      return settings.deadline;
    // Until two receives have been timed, the partner may still be in a long set-up or a
    // first step: allow ten minutes.
    return longest_interval > 0 ? std::max(120.0, 20.0 * longest_interval) : 600.0;
  }

  void Coupling::initialize()
  {
    std::sort(channels.begin(), channels.end(),
              [](const auto &a, const auto &b) { return a->spec.name < b->spec.name; });
    for (auto &c : channels)
      if (!c->spec.is_scalar())
        {
          auto m = meshes.find(c->spec.mesh);
          if (m == meshes.end())
            throw CouplingError(exit_run_failure, "channel " + c->spec.describe() +
                                                    " uses a mesh this program did not add");
          c->mesh = &m->second;
        }

    Handshake mine;
    mine.participant = settings.participant;
    mine.scene_hash  = hash_file(settings.scene_file);
    mine.scene_file  = settings.scene_file;
    mine.time_step   = settings.time_step;
    mine.start_time  = settings.start_time;
    mine.n_steps     = settings.n_steps;
    for (const auto &c : channels)
      mine.channels.push_back(c->spec);

    if (replaying())
      {
        replay = std::make_unique<Replay>(settings.replay_file, job.own, mine,
                                          settings.relative_tolerance);
        for (const auto &c : channels)
          replay->add_channel(c->spec, c->produce, c->mesh);
        if (settings.limit_cycle_decisions)
          {
            if (!replay->has_channel(decision_stream(settings.participant).name))
              throw CouplingError(exit_bad_input, settings.replay_file + ": the recording has no limit-cycle "
                                                  "decisions; the scene asks for them (Time/Run until limit cycle)",
                                  true);
            replay->add_channel(decision_stream(settings.participant), false, nullptr);
          }
        initialized = true;
        return;
      }

    // Everyone first meets in a non-blocking barrier, which waits without spinning, looks
    // for failures and has a deadline; the blocking set-up collectives come after it.
    MPI_Request ready;
    MPI_Ibarrier(MPI_COMM_WORLD, &ready);
    wait_one(ready, deadline(), "every participant to reach the coupling set-up");
    connect_partners();
    shake_hands(mine);
    build_plans();
    if (!settings.record_file.empty())
      {
        recording = std::make_unique<Recording>(settings.record_file, job.own, mine);
        for (const auto &c : channels)
          recording->add_channel(c->spec, c->mesh);
        if (settings.limit_cycle_decisions)
          recording->add_channel(decision_stream(settings.participant), nullptr);
      }
    for (auto &c : channels)
      if (!c->produce)
        post_receives(*c);
    initialized = true;
  }

  void Coupling::connect_partners()
  {
    for (const auto &[name, executable] : settings.participants)
      {
        if (name == settings.participant)
          continue;
        auto p        = std::make_unique<Partner>();
        p->name       = name;
        p->executable = executable;
        for (int a = 0; a < job.n_apps(); ++a)
          if (job.program_of_app[a] == executable)
            p->app = a;
        if (p->app < 0)
          throw CouplingError(exit_protocol_error, "participant " + name + " (" + executable +
                                                     ") is not part of this launch");
        partners.push_back(std::move(p));
      }
    std::sort(partners.begin(), partners.end(),
              [](const auto &a, const auto &b) { return a->app < b->app; });

    // Pairs in lexicographic order of application numbers: every program creates its
    // intercommunicators in the same global order, so the creation cannot deadlock.
    for (auto &p : partners)
      {
        const int lo = std::min(job.app, p->app), hi = std::max(job.app, p->app);
        MPI_Intercomm_create(job.own, 0, MPI_COMM_WORLD, job.first_rank_of_app[p->app],
                             1000 + 64 * lo + hi, &p->inter);
        MPI_Comm_remote_size(p->inter, &p->remote_size);
        p->low      = job.app < p->app;
        p->low_size = p->low ? job.ranks_of_app(job.app) : p->remote_size;
      }
  }

  void Coupling::shake_hands(const Handshake &mine)
  {
    const std::string text = mine.serialize();

    std::string problems;
    if (job.own_rank() == 0)
      for (auto &p : partners)
        {
          long                     length = long(text.size()), their_length = 0;
          std::vector<MPI_Request> r(2);
          MPI_Isend(&length, 1, MPI_LONG, 0, 1, p->inter, &r[0]);
          MPI_Irecv(&their_length, 1, MPI_LONG, 0, 1, p->inter, &r[1]);
          wait_all(r, deadline(), "the handshake of " + p->name, p->executable);
          std::string theirs(their_length, '\0');
          MPI_Isend(text.data(), int(length), MPI_CHAR, 0, 2, p->inter, &r[0]);
          MPI_Irecv(theirs.data(), int(their_length), MPI_CHAR, 0, 2, p->inter, &r[1]);
          wait_all(r, deadline(), "the handshake of " + p->name, p->executable);
          for (const auto &d : mine.differences(Handshake::parse(theirs)))
            problems += "\n  " + d;
        }

    // Everyone learns whether any pair disagreed, so all stop together with one code.
    int         failed_here = problems.empty() ? 0 : 1, failed_anywhere = 0;
    MPI_Request request;
    MPI_Iallreduce(&failed_here, &failed_anywhere, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &request);
    wait_one(request, deadline(), "the handshake of all participants");
    if (failed_anywhere)
      throw HandshakeMismatch(problems.empty()
                                ? std::string("the handshake between other participants failed; "
                                              "see their messages")
                                : "the handshake with the partners failed:" + problems);
  }

  void Coupling::build_plans()
  {
    for (auto &p : partners)
      {
        std::vector<Channel *> shared;
        for (auto &c : channels)
          if ((c->produce ? c->spec.consumer : c->spec.producer) == p->name)
            shared.push_back(c.get());
        for (std::size_t k = 0; k < shared.size(); ++k)
          {
            Channel &c = *shared[k];
            c.partner  = &*p;
            c.tag      = 100 + int(k);
            if (c.spec.is_scalar())
              {
                if (job.own_rank() == 0)
                  {
                    c.peers   = {0};
                    c.indices = {{}};
                  }
                continue;
              }
            if (p->merged == MPI_COMM_NULL)
              MPI_Intercomm_merge(p->inter, p->low ? 0 : 1, &p->merged);
            double h = c.mesh->min_edge;
            MPI_Allreduce(MPI_IN_PLACE, &h, 1, MPI_DOUBLE, MPI_MIN, p->merged);
            MatchInput in;
            in.tolerance   = settings.relative_tolerance * h;
            in.cell_size   = std::max(0.5 * h, 4 * in.tolerance);
            in.mesh_name   = c.spec.mesh;
            in.source_name = c.spec.producer;
            in.target_name = c.spec.consumer;
            if (c.produce)
              for (const int i : c.mesh->owned_indices())
                in.sources.push_back(c.mesh->points[i]);
            else
              {
                in.targets      = c.mesh->points;
                in.target_owned = c.mesh->owned;
              }
            const TransferPlan plan = match_vertices(p->merged, in);
            const auto        &lists = c.produce ? plan.send : plan.recv;
            const std::vector<int> owned = c.mesh->owned_indices();
            // Merged ranks: the lower application first.
            const int remote_offset = p->low ? p->low_size : 0;
            for (std::size_t r = 0; r < lists.size(); ++r)
              if (!lists[r].empty())
                {
                  c.peers.push_back(int(r) - remote_offset);
                  std::vector<int> local = lists[r];
                  if (c.produce) // sources were the owned vertices, in order
                    for (int &i : local)
                      i = owned[i];
                  c.indices.push_back(local);
                }
          }
      }
  }

  void Coupling::reset_requests(Channel &c)
  {
    c.buffers.resize(c.peers.size());
    c.payloads.resize(c.peers.size());
    c.requests.assign(c.peers.size(), MPI_REQUEST_NULL);
    c.payload_requests.assign(c.spec.is_scalar() ? 0 : c.peers.size(), MPI_REQUEST_NULL);
  }

  void Coupling::post_receives(Channel &c)
  {
    const bool scalar = c.spec.is_scalar();
    reset_requests(c);
    for (std::size_t k = 0; k < c.peers.size(); ++k)
      {
        c.buffers[k].resize(envelope_size + (scalar ? c.spec.components : 0));
        MPI_Irecv(c.buffers[k].data(), int(c.buffers[k].size()), MPI_DOUBLE, c.peers[k], c.tag,
                  c.partner->inter, &c.requests[k]);
        if (scalar)
          continue;
        c.payloads[k].resize(c.indices[k].size() * c.spec.components);
        MPI_Irecv(c.payloads[k].data(), int(c.payloads[k].size()), MPI_DOUBLE, c.peers[k],
                  c.tag + payload_tag_offset, c.partner->inter, &c.payload_requests[k]);
      }
    c.pending = true;
  }

  Coupling::Channel &Coupling::find(const std::string &name, bool produce)
  {
    if (!initialized)
      throw CouplingError(exit_run_failure, "coupling used before initialize()");
    for (auto &c : channels)
      if (c->spec.name == name && c->produce == produce)
        return *c;
    throw CouplingError(exit_run_failure, "channel '" + name + "' is not declared for " +
                                            (produce ? "sending" : "receiving") + " by " +
                                            settings.participant);
  }

  void Coupling::check_envelope(const Channel &c, const double *header, long step,
                                int iteration) const
  {
    if (long(header[1]) != step || int(header[2]) != iteration || int(header[0]) != c.tag)
      throw CouplingError(exit_protocol_error,
                          "protocol error on channel '" + c.spec.name + "' from " + c.partner->name +
                            ": expected step " + std::to_string(step) + " iteration " +
                            std::to_string(iteration) + ", received step " +
                            std::to_string(long(header[1])) + " iteration " +
                            std::to_string(int(header[2])));
  }

  void Coupling::check_finite(const Channel &c, long step, int iteration, const std::vector<double> &values) const
  {
    // A NaN stops the program that produced it, where and when it appears, instead of
    // travelling on to the partners. One pass over the values: negligible against a step.
    const auto bad = std::find_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); });
    if (bad == values.end())
      return;
    const std::size_t k = std::size_t(bad - values.begin());
    std::string       where;
    if (!c.spec.is_scalar())
      {
        const auto &x = c.mesh->points[k / c.spec.components];
        char        text[96];
        std::snprintf(text, sizeof text, " at the vertex (%.6g, %.6g, %.6g) m", x[0], x[1], x[2]);
        where = text;
      }
    throw CouplingError(exit_run_failure, c.what(step, iteration) + ": component " +
                                            std::to_string(k % c.spec.components) + where + " is " +
                                            std::to_string(*bad) + "; not sent");
  }

  void Coupling::send(const std::string &name, long step, int iteration,
                      const std::vector<double> &values)
  {
    set_current_step(step);
    Channel &c = find(name, true);
    if (replay)
      return replay->compare(name, step, iteration, values);
    const std::size_t expected =
      c.spec.components * (c.spec.is_scalar() ? 1 : c.mesh->points.size());
    if (values.size() != expected)
      throw CouplingError(exit_run_failure, "channel '" + name + "': " + std::to_string(values.size()) +
                                              " values given, " + std::to_string(expected) + " expected");
    if (take_poison()) // the reliability tests' injected NaN, as if the first value were one
      {
        std::vector<double> poisoned = values;
        poisoned.at(0) = std::numeric_limits<double>::quiet_NaN();
        check_finite(c, step, iteration, poisoned);
      }
    check_finite(c, step, iteration, values);
    if (c.pending)
      {
        wait_all(c.requests, deadline(), c.what(step, iteration) + ", previous send");
        wait_all(c.payload_requests, deadline(), c.what(step, iteration) + ", previous send");
      }
    const bool scalar = c.spec.is_scalar();
    reset_requests(c);
    for (std::size_t k = 0; k < c.peers.size(); ++k)
      {
        auto &b = c.buffers[k];
        b       = {double(c.tag), double(step), double(iteration)};
        if (scalar)
          b.insert(b.end(), values.begin(), values.end());
        MPI_Isend(b.data(), int(b.size()), MPI_DOUBLE, c.peers[k], c.tag, c.partner->inter,
                  &c.requests[k]);
        if (scalar)
          continue;
        auto &v = c.payloads[k];
        v.resize(c.indices[k].size() * c.spec.components);
        double *out = v.data();
        for (const int i : c.indices[k])
          out = std::copy_n(values.begin() + i * c.spec.components, c.spec.components, out);
        MPI_Isend(v.data(), int(v.size()), MPI_DOUBLE, c.peers[k], c.tag + payload_tag_offset,
                  c.partner->inter, &c.payload_requests[k]);
      }
    // A consumer that already waits takes the data within this budget; one that is busy
    // gets it at its next receive, when the fragments that remain move on.
    progress_for(c.payload_requests, 2e-3);
    c.pending = true;
    if (recording)
      recording->write(name, step, iteration, values);
  }

  void Coupling::receive(const std::string &name, long step, int iteration,
                         std::vector<double> &values)
  {
    set_current_step(step);
    Channel &c = find(name, false);
    if (replay)
      return replay->receive(name, step, iteration, values);
    values.assign(c.spec.components * (c.spec.is_scalar() ? 1 : c.mesh->points.size()), 0.0);
    wait_all(c.requests, deadline(), c.what(step, iteration), c.partner->executable);
    for (std::size_t k = 0; k < c.peers.size(); ++k)
      check_envelope(c, c.buffers[k].data(), step, iteration);
    wait_all_in_transit(c.payload_requests, deadline(), c.what(step, iteration));
    for (std::size_t k = 0; k < c.peers.size(); ++k)
      if (c.spec.is_scalar())
        std::copy_n(c.buffers[k].data() + envelope_size, c.spec.components, values.begin());
      else
        for (std::size_t j = 0; j < c.indices[k].size(); ++j)
          std::copy_n(c.payloads[k].data() + j * c.spec.components, c.spec.components,
                      values.begin() + c.indices[k][j] * c.spec.components);
    post_receives(c); // the next message can land while this step computes
    if (c.spec.is_scalar())
      {
        // Rank 0 received; the others wait in the broadcast with a slightly later deadline,
        // so that rank 0 names a missing partner first.
        MPI_Request request;
        MPI_Ibcast(values.data(), int(values.size()), MPI_DOUBLE, 0, job.own, &request);
        wait_one(request, deadline() + (job.own_rank() == 0 ? 0.0 : 2.0),
                 c.what(step, iteration) + " (broadcast from rank 0)", c.partner->executable);
      }
    const double t = now();
    if (last_receive > 0)
      longest_interval = std::max(longest_interval, t - last_receive);
    last_receive = t;
    if (recording)
      recording->write(name, step, iteration, values);
  }

  bool Coupling::stop_together(long step, bool mine)
  {
    if (!settings.limit_cycle_decisions)
      throw CouplingError(exit_run_failure, "a limit-cycle decision in a run that does not go until the limit cycle");
    const std::string   name = decision_stream(settings.participant).name;
    std::vector<double> decision{mine ? 1.0 : 0.0};
    if (replay)
      {
        replay->receive(name, step, 0, decision);
        // The judge's own verdict must be the recorded one where it repeats the arithmetic.
        if (settings.participant == "circulation" && settings.replay_tolerance == 0 && (decision.at(0) != 0) != mine)
          throw CouplingError(exit_run_failure, "replay: the limit-cycle verdict at step " + std::to_string(step) +
                                                  " differs from the recording", true);
        return decision.at(0) != 0;
      }
    // A wait here is on the judge (or, for the judge, on the partners finishing the step):
    // named for the launcher's search for a program that hangs.
    std::string judge;
    for (const auto &[participant, executable] : settings.participants)
      if (participant != settings.participant && (judge.empty() || participant == "circulation"))
        judge = executable;
    int         here = mine ? 1 : 0, anywhere = 0;
    MPI_Request request;
    MPI_Iallreduce(&here, &anywhere, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD, &request);
    wait_one(request, deadline(), "every participant's decision on the limit cycle at step " + std::to_string(step),
             judge);
    decision[0] = anywhere;
    if (recording)
      recording->write(name, step, 0, decision);
    return anywhere != 0;
  }

  std::vector<ReplayDifference> Coupling::finish()
  {
    std::vector<ReplayDifference> report;
    if (replay)
      {
        for (const auto &d : replay->differences())
          report.push_back({d.channel, d.records, d.max_abs, d.max_rel});
        std::string failures;
        bool        last_bits = true; // every failing channel within round-off of the recording
        for (const auto &d : report)
          if ((settings.replay_tolerance == 0 && d.max_abs > 0) ||
              (settings.replay_tolerance > 0 && d.max_rel > settings.replay_tolerance))
            {
              failures += "\n  channel '" + d.channel + "': " + describe(d);
              last_bits = last_bits && d.max_rel < 1e-13;
            }
        replay.reset();
        finished = true;
        if (!failures.empty())
          {
            std::ostringstream allowed;
            if (settings.replay_tolerance == 0)
              allowed << "bitwise";
            else
              allowed << "relative tolerance " << settings.replay_tolerance;
            // Sparse direct and AMG solvers on OpenBLAS differ in the last bits from one run to the
            // next on some processors: say so, instead of leaving it to look like a bug.
            if (settings.replay_tolerance == 0 && last_bits)
              failures += "\n  These are last-bit differences, which the linear solvers' libraries can give "
                          "from one run to the next (docs/coupling.md); 'set Replay tolerance = 1e-13' in "
                          "subsection Coupling accepts them.";
            throw CouplingError(exit_run_failure,
                                "replayed outputs differ from the recording (" + allowed.str() + "):" + failures);
          }
        return report;
      }
    for (auto &c : channels)
      if (c->pending)
        {
          if (c->produce)
            {
              wait_all(c->requests, deadline(), c->what(current_step(), 0) + ", last send");
              wait_all(c->payload_requests, deadline(), c->what(current_step(), 0) + ", last send");
            }
          else
            for (auto *list : {&c->requests, &c->payload_requests})
              for (auto &r : *list)
                if (r != MPI_REQUEST_NULL)
                  {
                    MPI_Cancel(&r);
                    MPI_Wait(&r, MPI_STATUS_IGNORE);
                  }
          c->pending = false;
        }
    recording.reset();
    finished = true;
    return report;
  }
} // namespace heart::coupling
