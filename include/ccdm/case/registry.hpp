// Registry tables of every enumerated case-file choice (SPEC.md): one row per value with its
// case-file name, its enum value and a one-line description. Parsing, the "valid choices are"
// messages, `ccdm check` and documentation all read these tables, so a new model adds one row.
#pragma once
#include <array>
#include <string>
#include <string_view>

#include "ccdm/case/case.hpp"

namespace ccdm::input {

template <class E>
struct EnumEntry {
  std::string_view name;  // as written in the case file
  E value;
  std::string_view description;  // one line, for messages and docs
};

template <class E>
struct EnumTable;  // specialised below: static constexpr std::array rows; key (for messages)

template <>
struct EnumTable<BoundaryKind> {
  static constexpr std::array<EnumEntry<BoundaryKind>, 2> rows{{
      {"wall", BoundaryKind::wall, "a flat wall with the wall material's properties"},
      {"periodic", BoundaryKind::periodic, "particles leaving one face re-enter at the opposite face"},
  }};
};

template <>
struct EnumTable<ContactModel> {
  static constexpr std::array<EnumEntry<ContactModel>, 3> rows{{
      {"hertz-mindlin", ContactModel::hertz_mindlin,
       "Hertz normal, Mindlin-Deresiewicz tangential, dimensionless damping (Xu & Yu 1997)"},
      {"hertz-restitution", ContactModel::hertz_restitution,
       "Hertz normal with damping from a restitution coefficient (Tsuji 1992 / LIGGGHTS)"},
      {"linear-spring-dashpot", ContactModel::linear_spring_dashpot,
       "linear normal and tangential springs with a dashpot set by restitution (Cundall & Strack 1979)"},
  }};
};

template <>
struct EnumTable<TensileForce> {
  static constexpr std::array<EnumEntry<TensileForce>, 2> rows{{
      {"allow", TensileForce::allow, "the damped normal force may become attractive near the end of a contact"},
      {"clamp", TensileForce::clamp, "the normal force is clamped at zero: a contact never pulls"},
  }};
};

template <>
struct EnumTable<InsertionMethod> {
  static constexpr std::array<EnumEntry<InsertionMethod>, 3> rows{{
      {"random", InsertionMethod::random, "random non-overlapping positions in a region"},
      {"file", InsertionMethod::file, "positions (and velocities) from a CSV file"},
      {"checkpoint", InsertionMethod::checkpoint, "the particles of a checkpoint file"},
  }};
};

template <>
struct EnumTable<Formulation> {
  static constexpr std::array<EnumEntry<Formulation>, 3> rows{{
      {"A", Formulation::A, "model A: pressure gradient shared by both phases (Feng & Yu 2004)"},
      {"A-surface", Formulation::A_surface, "model A with the pressure force as a surface integral (Feng & Yu 2004)"},
      {"B", Formulation::B, "model B: pressure gradient in the gas phase only (Feng & Yu 2004)"},
  }};
};

template <>
struct EnumTable<DragLaw> {
  static constexpr std::array<EnumEntry<DragLaw>, 5> rows{{
      {"di-felice", DragLaw::di_felice, "Di Felice (1994) voidage function"},
      {"ergun-wen-yu", DragLaw::ergun_wen_yu, "Ergun (1952) below voidage 0.8, Wen & Yu (1966) above"},
      {"koch-hill", DragLaw::koch_hill, "Koch & Hill (2001) lattice-Boltzmann fit"},
      {"beetstra", DragLaw::beetstra, "Beetstra, van der Hoef & Kuipers (2007) lattice-Boltzmann fit"},
      {"schiller-naumann", DragLaw::schiller_naumann, "Schiller & Naumann (1933) single sphere, no voidage correction"},
  }};
};

template <>
struct EnumTable<DiFeliceForm> {
  static constexpr std::array<EnumEntry<DiFeliceForm>, 2> rows{{
      {"original", DiFeliceForm::original, "the printed Di Felice force is the model-A drag (as CFDEM and Lethe)"},
      {"feng2004", DiFeliceForm::feng2004, "the printed Di Felice force is the model-B drag (as Feng & Yu 2004)"},
  }};
};

template <>
struct EnumTable<VoidageMethod> {
  static constexpr std::array<EnumEntry<VoidageMethod>, 2> rows{{
      {"centroid", VoidageMethod::centroid, "a particle's volume goes to the cell holding its centre"},
      {"divided", VoidageMethod::divided, "a particle's volume is shared by the cells it overlaps"},
  }};
};

template <>
struct EnumTable<GasInterpolation> {
  static constexpr std::array<EnumEntry<GasInterpolation>, 2> rows{{
      {"cell", GasInterpolation::cell,
       "a particle sees the cell values, weighted as its voidage (momentum-conservative)"},
      {"trilinear", GasInterpolation::trilinear,
       "a particle sees the trilinear interpolation of the 8 nearest cell centres"},
  }};
};

template <>
struct EnumTable<GasWalls> {
  static constexpr std::array<EnumEntry<GasWalls>, 2> rows{{
      {"no-slip", GasWalls::no_slip, "zero gas velocity at the side walls"},
      {"free-slip", GasWalls::free_slip, "no shear at the side walls"},
  }};
};

// The case-file name of an enum value ("hertz-mindlin").
template <class E>
constexpr std::string_view name_of(E value) {
  for (const auto& row : EnumTable<E>::rows)
    if (row.value == value) return row.name;
  return "?";
}

// The one-line description of an enum value.
template <class E>
constexpr std::string_view description_of(E value) {
  for (const auto& row : EnumTable<E>::rows)
    if (row.value == value) return row.description;
  return "?";
}

// "a, b, c": every valid name, in table order.
template <class E>
std::string valid_choices() {
  std::string s;
  for (const auto& row : EnumTable<E>::rows) {
    if (!s.empty()) s += ", ";
    s += row.name;
  }
  return s;
}

}  // namespace ccdm::input
