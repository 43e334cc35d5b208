#include "poresift/study/paper_plan.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace poresift::study {

const BedCase* PaperPlan::bed(std::string_view name) const noexcept {
  for (const auto& b : beds)
    if (b.name == name) return &b;
  return nullptr;
}

const FinesCase* PaperPlan::fines_case(std::string_view name) const noexcept {
  for (const auto& f : fines)
    if (f.name == name) return &f;
  return nullptr;
}

ExpressionError::ExpressionError(std::string message, std::size_t at)
    : std::runtime_error(fmt::format("{} (at character {})", message, at + 1)), offset(at) {}

namespace {

enum class Compare { lt, le, gt, ge, eq };

const char* symbol(Compare c) {
  switch (c) {
    case Compare::lt: return "<";
    case Compare::le: return "<=";
    case Compare::gt: return ">";
    case Compare::ge: return ">=";
    case Compare::eq: return "==";
  }
  return "?";
}

bool compare(double a, Compare c, double b) {
  switch (c) {
    case Compare::lt: return a < b;
    case Compare::le: return a <= b;
    case Compare::gt: return a > b;
    case Compare::ge: return a >= b;
    case Compare::eq: return a == b;
  }
  return false;
}

// A recursive-descent evaluator over the text (the grammar is a dozen lines; a parser library
// would be heavier than the parser). With `lookup` empty it only checks the syntax.
class Parser {
 public:
  Parser(std::string_view text, const QuantityLookup* lookup) : s_(text), lookup_(lookup) {}

  double expression() {
    double v = term();
    for (;;) {
      skip();
      if (peek('+')) {
        ++at_;
        v += term();
      } else if (peek('-')) {
        ++at_;
        v -= term();
      } else {
        return v;
      }
    }
  }

  std::optional<Compare> comparison() {
    skip();
    if (at_ + 1 < s_.size()) {
      const std::string_view two = s_.substr(at_, 2);
      if (two == "<=") return at_ += 2, Compare::le;
      if (two == ">=") return at_ += 2, Compare::ge;
      if (two == "==") return at_ += 2, Compare::eq;
    }
    if (peek('<')) return ++at_, Compare::lt;
    if (peek('>')) return ++at_, Compare::gt;
    return std::nullopt;
  }

  bool done() {
    skip();
    return at_ == s_.size();
  }
  std::size_t position() const noexcept { return at_; }
  [[noreturn]] void fail(const std::string& what) const { throw ExpressionError(what, at_); }
  const std::vector<std::string>& refs() const noexcept { return refs_; }
  const std::vector<std::pair<std::string, double>>& values() const noexcept { return values_; }

 private:
  void skip() {
    while (at_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[at_]))) ++at_;
  }
  bool peek(char c) const noexcept { return at_ < s_.size() && s_[at_] == c; }

  double term() {
    double v = factor();
    for (;;) {
      skip();
      if (peek('*')) {
        ++at_;
        v *= factor();
      } else if (peek('/')) {
        ++at_;
        v /= factor();
      } else {
        return v;
      }
    }
  }

  double factor() {
    skip();
    if (at_ >= s_.size()) fail("expected a number, {reference}, function or '('; the text ends");
    const char c = s_[at_];
    if (c == '-') {
      ++at_;
      return -factor();
    }
    if (c == '(') {
      ++at_;
      const double v = expression();
      skip();
      if (!peek(')')) fail("expected ')'");
      ++at_;
      return v;
    }
    if (c == '{') return reference();
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c))) return function();
    fail(fmt::format("unexpected '{}'", c));
  }

  double number() {
    const std::size_t start = at_;
    while (at_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[at_])) || s_[at_] == '.')) ++at_;
    if (at_ < s_.size() && (s_[at_] == 'e' || s_[at_] == 'E')) {
      ++at_;
      if (at_ < s_.size() && (s_[at_] == '+' || s_[at_] == '-')) ++at_;
      while (at_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[at_]))) ++at_;
    }
    const std::string text(s_.substr(start, at_ - start));
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size()) throw ExpressionError(fmt::format("'{}' is not a number", text), start);
    return v;
  }

  double reference() {
    const std::size_t start = at_;
    const std::size_t end = s_.find('}', at_);
    if (end == std::string_view::npos) fail("'{' without its '}'");
    std::string ref(s_.substr(at_ + 1, end - at_ - 1));
    if (ref.find(':') == std::string::npos || ref.front() == ':' || ref.back() == ':')
      throw ExpressionError(fmt::format("'{{{}}}' is not a reference: write {{CASE:QUANTITY}}", ref), start);
    at_ = end + 1;
    refs_.push_back(ref);
    if (lookup_ == nullptr) return 1.0;
    const std::optional<double> v = (*lookup_)(ref);
    if (!v) throw std::runtime_error(fmt::format("no value for {{{}}}", ref));
    values_.emplace_back(ref, *v);
    return *v;
  }

  double function() {
    const std::size_t start = at_;
    while (at_ < s_.size() && std::isalnum(static_cast<unsigned char>(s_[at_]))) ++at_;
    const std::string name(s_.substr(start, at_ - start));
    if (name == "inf") return std::numeric_limits<double>::infinity();
    static constexpr std::string_view kFunctions[] = {"abs", "min", "max", "log10"};
    if (std::find(std::begin(kFunctions), std::end(kFunctions), name) == std::end(kFunctions))
      throw ExpressionError(fmt::format("unknown name '{}'; allowed: abs, min, max, log10, inf", name), start);
    skip();
    if (!peek('(')) fail(fmt::format("expected '(' after {}", name));
    ++at_;
    std::vector<double> args{expression()};
    for (skip(); peek(','); skip()) {
      ++at_;
      args.push_back(expression());
    }
    if (!peek(')')) fail("expected ')' or ','");
    ++at_;
    const bool one = name == "abs" || name == "log10";
    if (one && args.size() != 1) throw ExpressionError(fmt::format("{} takes one argument", name), start);
    if (name == "abs") return std::abs(args[0]);
    if (name == "log10") return std::log10(args[0]);
    return name == "min" ? *std::min_element(args.begin(), args.end()) : *std::max_element(args.begin(), args.end());
  }

  std::string_view s_;
  const QuantityLookup* lookup_;
  std::size_t at_ = 0;
  std::vector<std::string> refs_;
  std::vector<std::pair<std::string, double>> values_;
};

std::string format_value(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.4g}", v);
}

ConditionResult run_condition(std::string_view text, const QuantityLookup* lookup) {
  Parser p(text, lookup);
  std::vector<double> operands{p.expression()};
  std::vector<Compare> ops;
  while (const auto op = p.comparison()) {
    ops.push_back(*op);
    operands.push_back(p.expression());
  }
  if (!p.done()) p.fail("expected a comparison (<, <=, >, >=, ==) or the end");
  if (ops.empty()) throw ExpressionError("a condition needs a comparison (<, <=, >, >=, ==)", text.size());
  ConditionResult r{true, {}};
  for (std::size_t k = 0; k < ops.size(); ++k) {
    r.holds = r.holds && compare(operands[k], ops[k], operands[k + 1]);
    if (k == 0) r.evidence = format_value(operands[0]);
    r.evidence += fmt::format(" {} {}", symbol(ops[k]), format_value(operands[k + 1]));
  }
  if (!p.values().empty()) {
    std::string where;
    for (const auto& [ref, v] : p.values()) where += fmt::format("{}{} = {}", where.empty() ? "" : "; ", ref, format_value(v));
    r.evidence += " (" + where + ")";
  }
  return r;
}

}  // namespace

std::vector<std::string> references(std::string_view text) {
  // Both forms share the reference syntax; parse as a condition if it has a comparison.
  Parser p(text, nullptr);
  p.expression();
  while (p.comparison()) p.expression();
  if (!p.done()) p.fail("unexpected text");
  return p.refs();
}

double evaluate_expression(std::string_view expression, const QuantityLookup& lookup) {
  Parser p(expression, &lookup);
  const double v = p.expression();
  if (!p.done()) p.fail("expected an operator or the end");
  return v;
}

ConditionResult evaluate_condition(std::string_view condition, const QuantityLookup& lookup) {
  return run_condition(condition, &lookup);
}

void check_syntax(std::string_view text, bool condition) {
  if (condition) {
    run_condition(text, nullptr);
    return;
  }
  Parser p(text, nullptr);
  p.expression();
  if (!p.done()) p.fail("expected an operator or the end");
}

}  // namespace poresift::study

namespace poresift::study {

Reference split_reference(std::string_view ref) {
  const std::size_t colon = ref.find(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == ref.size())
    throw std::invalid_argument(fmt::format("'{}' is not CASE:QUANTITY", ref));
  Reference r;
  r.case_name = std::string(ref.substr(0, colon));
  std::string_view q = ref.substr(colon + 1);
  const std::size_t open = q.find('(');
  if (open != std::string_view::npos) {
    if (q.back() != ')') throw std::invalid_argument(fmt::format("'{}': the argument's ')' is missing", ref));
    r.argument = std::string(q.substr(open + 1, q.size() - open - 2));
    q = q.substr(0, open);
  }
  r.quantity = std::string(q);
  return r;
}

std::string check_reference(const PaperPlan& plan, std::string_view ref) {
  Reference r;
  try {
    r = split_reference(ref);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  const auto known = [&](const auto& list) { return std::find(std::begin(list), std::end(list), r.quantity) != std::end(list); };
  const bool with_argument = r.quantity == "Pp" || r.quantity == "overlap_fraction_above" || r.quantity == "Pp_maxdiff";
  if (plan.bed(r.case_name) != nullptr) {
    if (!known(kBedQuantities)) return fmt::format("'{}' is not a quantity of a bed case", r.quantity);
  } else if (plan.fines_case(r.case_name) != nullptr) {
    if (!known(kFinesQuantities)) return fmt::format("'{}' is not a quantity of a fines case", r.quantity);
  } else {
    return fmt::format("no bed or fines case is named '{}'", r.case_name);
  }
  if (with_argument && r.argument.empty()) return fmt::format("{} needs an argument: {}(...)", r.quantity, r.quantity);
  if (!with_argument && !r.argument.empty()) return fmt::format("{} takes no argument", r.quantity);
  if (r.quantity == "Pp_maxdiff" && plan.bed(r.argument) == nullptr)
    return fmt::format("Pp_maxdiff({}): no bed case is named '{}'", r.argument, r.argument);
  if (r.quantity == "Pp" || r.quantity == "overlap_fraction_above") {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(r.argument, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != r.argument.size() || !std::isfinite(v)) return fmt::format("{}({}): the argument must be a number", r.quantity, r.argument);
  }
  return {};
}

}  // namespace poresift::study
