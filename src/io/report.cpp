#include "poresift/io/report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "poresift/io/csv.hpp"

namespace poresift::io {

namespace {

using study::Verdict;

std::string number(double x) {
  if (std::isnan(x)) return "—";
  if (x != 0.0 && (std::abs(x) >= 1e5 || std::abs(x) < 1e-3)) return fmt::format("{:.4g}", x);
  return fmt::format("{:.4g}", x);
}

std::string verdict_word(Verdict v) {
  switch (v) {
    case Verdict::agrees: return "agrees";
    case Verdict::differs: return "differs";
    case Verdict::not_compared: return "not compared";
  }
  return "";
}

// Ours with its 95 % interval and, when replicated, each realisation.
std::string ours_cell(const study::ReportNumber& n) {
  std::string cell = number(n.ours);
  if (n.interval.present()) cell += fmt::format(" [{}, {}]", number(n.interval.lo), number(n.interval.hi));
  if (!n.replicates.empty()) {
    cell += " (seeds:";
    for (std::size_t k = 0; k < n.replicates.size(); ++k) cell += (k ? ", " : " ") + number(n.replicates[k]);
    cell += ")";
  }
  return cell;
}

std::string alternatives_cell(const study::ReportNumber& n) {
  std::string cell;
  for (const auto& a : n.alternatives) {
    if (!cell.empty()) cell += "; ";
    cell += fmt::format("{}: {}", a.label, number(a.value));
    if (a.interval.present()) cell += fmt::format(" [{}, {}]", number(a.interval.lo), number(a.interval.hi));
    if (!std::isnan(a.value) && !std::isnan(n.paper))
      cell += std::abs(a.value - n.paper) <= n.tolerance ? " (agrees)" : " (differs)";
  }
  return cell.empty() ? "—" : cell;
}

std::string note_cell(const study::ReportNumber& n) {
  std::string cell = n.note;
  if (n.interval.present()) cell += (cell.empty() ? "" : "; ") + std::string("interval: ") + n.interval.basis;
  if (!n.tolerance_reason.empty()) cell += (cell.empty() ? "" : "; ") + std::string("tolerance: ") + n.tolerance_reason;
  return cell;
}

template <class Row>
std::vector<const Row*> of_origin(const std::vector<Row>& rows, study::Origin origin) {
  std::vector<const Row*> out;
  for (const auto& r : rows)
    if (r.origin == origin) out.push_back(&r);
  return out;
}

// A section's tables in one layout for every format: the paper's numbers and claims, then our own
// checks under `checks_intro`; `numbers` and `claims` write one table each.
template <class NumbersTable, class ClaimsTable>
std::string section_tables(const study::ReportSection& s, NumbersTable numbers, ClaimsTable claims, const std::string& checks_intro) {
  std::string out;
  if (const auto rows = of_origin(s.numbers, study::Origin::paper); !rows.empty()) out += numbers(rows);
  if (const auto rows = of_origin(s.claims, study::Origin::paper); !rows.empty()) out += claims(rows);
  const auto check_numbers = of_origin(s.numbers, study::Origin::check);
  const auto check_claims = of_origin(s.claims, study::Origin::check);
  if (check_numbers.empty() && check_claims.empty()) return out;
  out += checks_intro;
  if (!check_numbers.empty()) out += numbers(check_numbers);
  if (!check_claims.empty()) out += claims(check_claims);
  return out;
}

constexpr const char* kChecksIntro = "Our own checks (not the paper's numbers or claims; not counted in the headline):";

std::string headline(const study::ReportTotals& t) {
  return fmt::format("The paper's numbers: {} agree with ours within their stated tolerance, {} differ, {} cannot be compared "
                     "(each row says why). The paper's claims: {} hold, {} fail. Our own consistency checks, not counted "
                     "above: {} hold, {} fail{}.",
                     t.numbers_agree, t.numbers_differ, t.numbers_not_compared, t.claims_hold, t.claims_fail, t.checks_hold,
                     t.checks_fail, t.checks_not_compared ? fmt::format(", {} not computed", t.checks_not_compared) : "");
}

std::string difference(const study::ReportNumber& n) {
  if (n.verdict() == Verdict::not_compared) return "—";
  return fmt::format("{:+.3g}", n.ours - n.paper);
}

// JSON string and number literals (the report is small and flat: no library needed for it).
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        else out += c;
    }
  }
  return out + "\"";
}
std::string json_number(double x) { return std::isfinite(x) ? fmt::format("{:.17g}", x) : "null"; }

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string markdown_numbers(const std::vector<const study::ReportNumber*>& rows) {
  std::string md = "| quantity | paper | poresift [95 % interval] | difference | tolerance | verdict | other readings | note |\n"
                   "|---|---|---|---|---|---|---|---|\n";
  for (const auto* n : rows)
    md += fmt::format("| {} | {} | {} | {} | ±{} | {} | {} | {} |\n", n->quantity, number(n->paper), ours_cell(*n),
                      difference(*n), number(n->tolerance), verdict_word(n->verdict()), alternatives_cell(*n), note_cell(*n));
  return md + "\n";
}

std::string markdown_claims(const std::vector<const study::ReportClaim*>& rows) {
  std::string md = "| claim | holds | evidence |\n|---|---|---|\n";
  for (const auto* c : rows) md += fmt::format("| {} | {} | {} |\n", c->claim, c->holds ? "yes" : "**no**", c->evidence);
  return md + "\n";
}

std::string markdown(const study::Report& r) {
  const study::ReportTotals t = study::totals(r);
  std::string md = fmt::format("# {}\n\n", r.title);
  md += fmt::format("{}{} Wall time {:.0f} s. {}\n\n",
                    r.quick ? "**Quick run** (reduced sizes: numbers are indicative; claims are checked). " : "", headline(t),
                    r.wall_time_s, r.machine);
  md += "| section | paper's numbers agree / differ | paper's claims hold / fail | our checks hold / fail | time |\n"
        "|---|---|---|---|---|\n";
  for (const auto& s : r.sections) {
    study::Report one;
    one.sections = {s};
    const study::ReportTotals st = study::totals(one);
    md += fmt::format("| [{}](#{}) | {} / {} | {} / {} | {} / {} | {:.1f} s{} |\n", s.title, s.id, st.numbers_agree,
                      st.numbers_differ, st.claims_hold, st.claims_fail, st.checks_hold, st.checks_fail, s.wall_time_s,
                      s.cached ? " (cached)" : "");
  }
  for (const auto& s : r.sections) {
    md += fmt::format("\n<a id=\"{}\"></a>\n## {}\n\n", s.id, s.title);
    for (const auto& fig : s.figures) md += fmt::format("![{}]({})\n\n", fig, fig);
    md += section_tables(s, markdown_numbers, markdown_claims, std::string(kChecksIntro) + "\n\n");
    if (!s.discussion.empty()) md += s.discussion + "\n\n";
    if (!s.data.empty()) {
      md += "Data:";
      for (const auto& d : s.data) md += fmt::format(" [{}]({})", d, d);
      md += "\n";
    }
  }
  return md;
}

std::string html_numbers(const std::vector<const study::ReportNumber*>& rows) {
  std::string h = "<table><tr><th>quantity</th><th>paper</th><th>poresift [95 % interval]</th><th>difference</th><th>tolerance</th>"
                  "<th>verdict</th><th>other readings</th><th>note</th></tr>\n";
  for (const auto* n : rows) {
    const std::string v = verdict_word(n->verdict());
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>±{}</td><td class=\"{}\">{}</td><td>{}</td><td>{}</td></tr>\n",
                     html_escape(n->quantity), number(n->paper), html_escape(ours_cell(*n)), difference(*n), number(n->tolerance),
                     v == "not compared" ? "" : v, v, html_escape(alternatives_cell(*n)), html_escape(note_cell(*n)));
  }
  return h + "</table>\n";
}

std::string html_claims(const std::vector<const study::ReportClaim*>& rows) {
  std::string h = "<table><tr><th>claim</th><th>holds</th><th>evidence</th></tr>\n";
  for (const auto* c : rows)
    h += fmt::format("<tr><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>\n", html_escape(c->claim), c->holds ? "yes" : "no",
                     c->holds ? "yes" : "no", html_escape(c->evidence));
  return h + "</table>\n";
}

std::string html(const std::filesystem::path& dir, const study::Report& r) {
  const study::ReportTotals t = study::totals(r);
  std::string h = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + html_escape(r.title) +
                  "</title>\n<style>body{font-family:sans-serif;max-width:80em;margin:auto;padding:1em}"
                  "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.2em .5em;"
                  "text-align:left}th{background:#eee}.differs,.no{color:#b00;font-weight:bold}"
                  ".agrees,.yes{color:#070}img{max-width:100%}</style></head><body>\n";
  h += "<h1>" + html_escape(r.title) + "</h1>\n";
  h += fmt::format("<p>{}{} Wall time {:.0f} s. {}</p>\n", r.quick ? "<b>Quick run</b> (reduced sizes). " : "",
                   html_escape(headline(t)), r.wall_time_s, html_escape(r.machine));
  for (const auto& s : r.sections) {
    h += fmt::format("<h2 id=\"{}\">{}</h2>\n", s.id, html_escape(s.title));
    for (const auto& fig : s.figures) {
      std::ifstream in(dir / fig, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (bytes.empty()) h += "<p>(figure " + html_escape(fig) + " missing)</p>\n";
      else h += "<p><img alt=\"" + html_escape(fig) + "\" src=\"data:image/png;base64," + base64(bytes) + "\"></p>\n";
    }
    h += section_tables(s, html_numbers, html_claims, std::string("<p>") + kChecksIntro + "</p>\n");
    if (!s.discussion.empty()) h += "<p>" + html_escape(s.discussion) + "</p>\n";
  }
  return h + "</body></html>\n";
}

std::string json(const study::Report& r) {
  const study::ReportTotals t = study::totals(r);
  std::string j = "{\n";
  j += fmt::format("  \"title\": {},\n  \"quick\": {},\n  \"machine\": {},\n  \"wall_time_s\": {},\n", json_string(r.title),
                   r.quick ? "true" : "false", json_string(r.machine), json_number(r.wall_time_s));
  j += fmt::format("  \"totals\": {{\"numbers_agree\": {}, \"numbers_differ\": {}, \"numbers_not_compared\": {}, "
                   "\"claims_hold\": {}, \"claims_fail\": {}, \"checks_hold\": {}, \"checks_fail\": {}, \"checks_not_compared\": {}}},\n",
                   t.numbers_agree, t.numbers_differ, t.numbers_not_compared, t.claims_hold, t.claims_fail, t.checks_hold,
                   t.checks_fail, t.checks_not_compared);
  j += "  \"sections\": [";
  for (std::size_t i = 0; i < r.sections.size(); ++i) {
    const auto& s = r.sections[i];
    j += i ? ",\n    {" : "\n    {";
    j += fmt::format("\"id\": {}, \"title\": {}, \"wall_time_s\": {}, \"cached\": {},\n      \"figures\": [", json_string(s.id),
                     json_string(s.title), json_number(s.wall_time_s), s.cached ? "true" : "false");
    for (std::size_t k = 0; k < s.figures.size(); ++k) j += (k ? ", " : "") + json_string(s.figures[k]);
    j += "], \"data\": [";
    for (std::size_t k = 0; k < s.data.size(); ++k) j += (k ? ", " : "") + json_string(s.data[k]);
    j += "],\n      \"numbers\": [";
    for (std::size_t k = 0; k < s.numbers.size(); ++k) {
      const auto& n = s.numbers[k];
      std::string replicates = "[";
      for (const double v : n.replicates) replicates += (replicates.size() > 1 ? ", " : "") + json_number(v);
      replicates += "]";
      std::string alternatives = "[";
      for (const auto& a : n.alternatives)
        alternatives += fmt::format("{}{{\"label\": {}, \"value\": {}, \"interval\": [{}, {}]}}", alternatives.size() > 1 ? ", " : "",
                                    json_string(a.label), json_number(a.value), json_number(a.interval.lo), json_number(a.interval.hi));
      alternatives += "]";
      j += fmt::format("{}\n        {{\"quantity\": {}, \"origin\": {}, \"paper\": {}, \"poresift\": {}, \"interval\": [{}, {}], "
                       "\"interval_basis\": {}, \"replicates\": {}, \"tolerance\": {}, \"tolerance_reason\": {}, \"unit\": {}, "
                       "\"verdict\": {}, \"alternatives\": {}, \"note\": {}}}",
                       k ? "," : "", json_string(n.quantity), json_string(n.origin == study::Origin::paper ? "paper" : "check"),
                       json_number(n.paper), json_number(n.ours), json_number(n.interval.lo), json_number(n.interval.hi),
                       json_string(n.interval.basis), replicates, json_number(n.tolerance), json_string(n.tolerance_reason),
                       json_string(n.unit), json_string(verdict_word(n.verdict())), alternatives, json_string(n.note));
    }
    j += "],\n      \"claims\": [";
    for (std::size_t k = 0; k < s.claims.size(); ++k) {
      const auto& c = s.claims[k];
      j += fmt::format("{}\n        {{\"claim\": {}, \"origin\": {}, \"holds\": {}, \"evidence\": {}}}", k ? "," : "",
                       json_string(c.claim), json_string(c.origin == study::Origin::paper ? "paper" : "check"),
                       c.holds ? "true" : "false", json_string(c.evidence));
    }
    j += fmt::format("],\n      \"discussion\": {}}}", json_string(s.discussion));
  }
  return j + "\n  ]\n}\n";
}

}  // namespace

void write_report(const std::filesystem::path& dir, const study::Report& report) {
  write_file_atomically(dir / "report.md", markdown(report));
  write_file_atomically(dir / "report.html", html(dir, report));
  write_file_atomically(dir / "report.json", json(report));
}

}  // namespace poresift::io
