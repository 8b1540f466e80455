#pragma once

#include "ale_parameters.h"
#include "program.h"
#include "summary.h"
#include "tet_mesh.h"

#include <string>
#include <vector>

namespace heart::ale
{
  /// The mesh-quality stress test: each lifting of ALE/Compare liftings in turn on the same
  /// prescribed wall motion, until it inverts an element or its solver fails. For each one:
  /// the largest ejection fraction it survived, its worst quality and min det F at the
  /// comparison ejection fraction, and its iterations and time per step. Each lifting's own
  /// outputs go to its folder; liftings.csv and the log get the table.
  class LiftingStudy
  {
  public:
    LiftingStudy(RunContext &context, const AleParameters &parameters, TetMesh mesh);
    void run(Summary &summary);

  private:
    struct Result
    {
      LiftingChoice choice;
      double        largest_ejection = 0;
      bool          survived         = false;
      double        quality_at = 0, min_det_F_at = 0, ejection_at = 0; ///< at the comparison fraction (NaN: not reached)
      /// Up to the comparison fraction (the range of a heartbeat), not the last steps before the failure.
      double        newton_per_step = 0, krylov_per_step = 0, ms_per_step = 0;
      std::string   failure;
    };
    Result run_one(const LiftingChoice &choice);
    void   report(const std::vector<Result> &results, Summary &summary) const;

    RunContext    &context;
    AleParameters  p;
    TetMesh        mesh;
  };
} // namespace heart::ale
