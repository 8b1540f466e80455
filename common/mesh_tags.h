#pragma once

// The numeric tags of every mesh the project writes or reads: cell material ids (subdomains) and
// boundary ids (face tags). They follow the reference paper's figure 1; this is the only place
// that defines them (docs/geometry.md has the same table for people).
namespace heart::tags
{
  // Solid subdomains (Ω_s^LV, Ω_s^LA, Ω_s^AA, Ω_s^ring).
  inline constexpr unsigned int solid_lv   = 1;
  inline constexpr unsigned int solid_la   = 2;
  inline constexpr unsigned int solid_aa   = 3;
  inline constexpr unsigned int solid_ring = 4;
  // Fluid subdomains (Ω_f^LV, Ω_f^LA, Ω_f^AA, Ω_f^ring).
  inline constexpr unsigned int fluid_lv   = 11;
  inline constexpr unsigned int fluid_la   = 12;
  inline constexpr unsigned int fluid_aa   = 13;
  inline constexpr unsigned int fluid_ring = 14;

  inline constexpr bool is_solid(unsigned int material) { return material >= 1 && material <= 4; }
  inline constexpr bool is_fluid(unsigned int material) { return material >= 11 && material <= 14; }

  // Boundaries. Σ (the fluid-solid interface) carries the same id in both meshes; in a
  // solid-only case it is the endocardium, in a rigid fluid case it is the no-slip wall.
  inline constexpr unsigned int epicardium  = 1;  ///< Γ_s^epi, outer wall of the solid
  inline constexpr unsigned int solid_pv    = 2;  ///< Γ_s^PV, pulmonary-vein sections (solid)
  inline constexpr unsigned int solid_ao    = 3;  ///< Γ_s^ao, aortic outlet section (solid)
  inline constexpr unsigned int fluid_pv    = 12; ///< Γ_f^PV, pulmonary-vein inlets (fluid)
  inline constexpr unsigned int fluid_ao    = 13; ///< Γ_f^ao, aortic outlet (fluid)
  inline constexpr unsigned int sigma       = 20; ///< Σ, fluid-solid interface / endocardium
  inline constexpr unsigned int base        = 30; ///< cut base plane of a stand-alone ventricle
  inline constexpr unsigned int obstacle    = 40; ///< rigid obstacle inside a channel (DFG)
  inline constexpr unsigned int clamped     = 50; ///< clamped face of a benchmark (Land beam x = 0)
  inline constexpr unsigned int loaded      = 51; ///< loaded face of a benchmark (Land beam z = 0)
  inline constexpr unsigned int unassigned  = 255; ///< never written: a face no rule classified
} // namespace heart::tags
