// The contact law of a run: a std::variant of the three laws of include/ccdm/dem/contact/,
// chosen once from Case::contact.model (make_contact_model) and dispatched once per sweep with
// std::visit (compute_contact_forces). The registry table below names every law with its
// factory, a one-line description and its reference; adding a law touches its header, one
// registry row, the variant and its tests.
#pragma once
#include <array>
#include <string_view>
#include <variant>

#include "ccdm/case/case.hpp"
#include "ccdm/dem/contact/hertz_mindlin.hpp"
#include "ccdm/dem/contact/hertz_restitution.hpp"
#include "ccdm/dem/contact/linear_spring_dashpot.hpp"

namespace ccdm::dem {

using ContactModel = std::variant<HertzMindlin, HertzRestitution, LinearSpringDashpot>;

struct ContactModelInfo {
  std::string_view name;      // as in the case file (contact.model)
  ::ccdm::ContactModel kind;  // Case enum
  ContactModel (*make)(const Case&);
  std::string_view description;
  std::string_view reference;
};

inline constexpr std::array<ContactModelInfo, 3> contact_model_registry{{
    {"hertz-mindlin", ::ccdm::ContactModel::hertz_mindlin,
     [](const Case& c) -> ContactModel { return HertzMindlin::from_case(c); },
     "Hertz normal, Mindlin-Deresiewicz tangential, dimensionless damping c_n = c_t (prefactor 6 or 8)",
     "Xu & Yu 1997 CES 52:2785; Zhu et al. 2007 CES 62:3378 Table 1; PHYSICS.md 1.2"},
    {"hertz-restitution", ::ccdm::ContactModel::hertz_restitution,
     [](const Case& c) -> ContactModel { return HertzRestitution::from_case(c); },
     "Hertz normal + incremental Mindlin tangential spring, damping set by a restitution coefficient",
     "Tsuji et al. 1992 Powder Technol. 71:239; LIGGGHTS normal_model_hertz.h; PHYSICS.md 1.5a"},
    {"linear-spring-dashpot", ::ccdm::ContactModel::linear_spring_dashpot,
     [](const Case& c) -> ContactModel { return LinearSpringDashpot::from_case(c); },
     "linear normal and tangential springs with dashpots set by a restitution coefficient",
     "Cundall & Strack 1979 Geotechnique 29:47; PHYSICS.md 1.5b"},
}};

inline const ContactModelInfo& contact_model_info(::ccdm::ContactModel kind) {
  for (const auto& r : contact_model_registry)
    if (r.kind == kind) return r;
  throw Error(ExitCode::other, "contact model not in the registry");
}

// The law of the case, with all coefficient tables precomputed.
inline ContactModel make_contact_model(const Case& c) { return contact_model_info(c.contact.model).make(c); }

// Whether the law keeps tangential history (some pair has friction) / rolling resistance.
inline bool has_friction(const ContactModel& m) {
  return std::visit([](const auto& x) { return x.friction; }, m);
}
inline bool has_rolling(const ContactModel& m) {
  return std::visit([](const auto& x) { return x.rolling; }, m);
}

}  // namespace ccdm::dem
