#pragma once
// The registered contact laws: one line each. A law is one header (contact/law.hpp says what it
// holds); registering it here makes it a choice of every engine, of the time-step guard, of the
// static checks and of the scene file's `contact_model` (docs/contact_laws.md, "How to add a
// contact law").
#include <string_view>

#include "poresift/contact/hertz_mindlin.hpp"
#include "poresift/contact/hooke_viscous.hpp"
#include "poresift/contact/law.hpp"
#include "poresift/contact/linear.hpp"

namespace poresift::contact {

using ContactLaws = LawList<HertzMindlinLaw, LinearLaw, HookeViscousLaw>;

// A configuration's choice of law with its parameters, and an engine's table of pairs.
using LawParameters = ContactLaws::Parameters;
using PairTables = ContactLaws::Tables;

// The law's name (scene files, messages).
inline std::string_view law_name(const LawParameters& parameters) noexcept {
  return ContactLaws::names[parameters.index()];
}

}  // namespace poresift::contact
