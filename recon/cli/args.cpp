#include "recon/cli/args.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <type_traits>
#include <cstdio>
#include <iostream>
#include <sstream>

namespace pm::cli {

namespace {

template <class T>
T parse_number(const std::string& option, const std::string& text, const Range& range) {
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec == std::errc::result_out_of_range)
    throw UsageError("--" + option + ": " + text + " is out of range" +
                     (range.text().empty() ? std::string() : " (expected " + range.text() + ")"));
  if (ec != std::errc() || ptr != end || text.empty())
    throw UsageError("--" + option + ": expected a number, got '" + text + "'");
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(value)) throw UsageError("--" + option + ": expected a finite number, got '" + text + "'");
  if (!range.contains(static_cast<double>(value)))
    throw UsageError("--" + option + ": must be " + range.text() + ", got " + text);
  return value;
}

std::string activity;  // note_activity

}  // namespace

std::string Range::text() const {
  const bool low = std::isfinite(min), high = std::isfinite(max);
  if (low && high) return "in [" + number_text(min) + ", " + number_text(max) + "]";
  if (low) return (min_exclusive ? "> " : ">= ") + number_text(min);
  if (high) return "<= " + number_text(max);
  return "";
}

void note_activity(const std::string& what) { activity = what; }

ArgParser::ArgParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {}

void ArgParser::positional(const std::string& name, const std::string& help, std::vector<std::string>* out,
                           int min_count, int max_count) {
  positionals_.push_back({name, help, out, min_count, max_count});
}

void ArgParser::option(const std::string& name, char short_name, const std::string& metavar,
                       const std::string& help, std::string* out) {
  options_.push_back({name, short_name, metavar, help, *out, "", [out](const std::string& v) { *out = v; }});
}

void ArgParser::option(const std::string& name, char short_name, const std::string& metavar,
                       const std::string& help, int* out, Range range) {
  options_.push_back({name, short_name, metavar, help, std::to_string(*out), range.text(),
                      [out, name, range](const std::string& v) { *out = parse_number<int>(name, v, range); }});
}

std::string number_text(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

void ArgParser::option(const std::string& name, char short_name, const std::string& metavar,
                       const std::string& help, double* out, Range range) {
  options_.push_back({name, short_name, metavar, help, number_text(*out), range.text(),
                      [out, name, range](const std::string& v) { *out = parse_number<double>(name, v, range); }});
}

void ArgParser::option(const std::string& name, char short_name, const std::string& metavar,
                       const std::string& help, std::uint64_t* out, Range range) {
  options_.push_back({name, short_name, metavar, help, std::to_string(*out), range.text(),
                      [out, name, range](const std::string& v) { *out = parse_number<std::uint64_t>(name, v, range); }});
}

void ArgParser::flag(const std::string& name, const std::string& help, bool* out) {
  options_.push_back({name, 0, "", help, "", "", [out](const std::string&) { *out = true; }});
}

ArgParser::Option* ArgParser::find_long(const std::string& name) {
  for (auto& o : options_)
    if (o.name == name) return &o;
  return nullptr;
}

ArgParser::Option* ArgParser::find_short(char c) {
  for (auto& o : options_)
    if (o.short_name != 0 && o.short_name == c) return &o;
  return nullptr;
}

bool ArgParser::parse(int argc, char** argv, int first) {
  std::vector<std::string> loose;
  bool only_positionals = false;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (only_positionals || arg.size() < 2 || arg[0] != '-' ||
        (arg[1] != '-' && !std::isalpha(static_cast<unsigned char>(arg[1])))) {
      loose.push_back(arg);
      continue;
    }
    if (arg == "--") {
      only_positionals = true;
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      std::cout << usage();
      return false;
    }
    Option* opt = nullptr;
    std::string value;
    bool has_value = false;
    if (arg[1] == '-') {
      std::string name = arg.substr(2);
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      opt = find_long(name);
      if (!opt) throw UsageError("unknown option --" + name + " (see pelvimesh " + command_ + " --help)");
    } else {
      if (arg.size() != 2) throw UsageError("unknown option " + arg + " (see pelvimesh " + command_ + " --help)");
      opt = find_short(arg[1]);
      if (!opt) throw UsageError("unknown option " + arg + " (see pelvimesh " + command_ + " --help)");
    }
    if (opt->metavar.empty()) {
      if (has_value) throw UsageError("--" + opt->name + " takes no value");
      opt->set("");
    } else {
      if (!has_value) {
        if (i + 1 >= argc) throw UsageError("--" + opt->name + " needs a value (" + opt->metavar + ")");
        value = argv[++i];
      }
      opt->set(value);
    }
    if (opt->seen && opt->metavar.empty() == false)
      throw UsageError("--" + opt->name + " given more than once");
    opt->seen = true;
  }
  std::size_t next = 0;
  for (std::size_t p = 0; p < positionals_.size(); ++p) {
    auto& pos = positionals_[p];
    std::size_t reserved = 0;  // minimum counts of the positionals after this one
    for (std::size_t q = p + 1; q < positionals_.size(); ++q) reserved += positionals_[q].min_count;
    std::size_t available = loose.size() > next + reserved ? loose.size() - next - reserved : 0;
    std::size_t take = pos.max_count < 0 ? available : std::min<std::size_t>(available, pos.max_count);
    if (take < static_cast<std::size_t>(pos.min_count))
      throw UsageError("missing " + pos.name + " (see pelvimesh " + command_ + " --help)");
    pos.out->assign(loose.begin() + next, loose.begin() + next + take);
    next += take;
  }
  if (next < loose.size()) throw UsageError("unexpected argument '" + loose[next] + "'");
  return true;
}

std::string ArgParser::usage() const {
  std::ostringstream out;
  out << "usage: pelvimesh " << command_;
  if (!options_.empty()) out << " [options]";
  for (const auto& p : positionals_) {
    out << ' ' << (p.min_count == 0 ? "[" : "") << p.name << (p.max_count != 1 ? "..." : "")
        << (p.min_count == 0 ? "]" : "");
  }
  out << "\n\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    out << "\narguments:\n";
    for (const auto& p : positionals_) out << "  " << p.name << "\n      " << p.help << "\n";
  }
  out << "\noptions:\n  -h, --help\n      show this help and exit\n";
  for (const auto& o : options_) {
    out << "  ";
    if (o.short_name) out << '-' << o.short_name << ", ";
    out << "--" << o.name;
    if (!o.metavar.empty()) out << ' ' << o.metavar;
    out << "\n      " << o.help;
    // A help text that states its own default (one that depends on another option, e.g. --quick)
    // gets only the range: the variable's initial value is then a "not given" marker.
    if (o.help.find("(default ") != std::string::npos) {
      if (!o.range_text.empty()) out << " (" << o.range_text << ")";
    } else if (!o.metavar.empty() && !o.default_text.empty()) {
      out << " (default: " << o.default_text << (o.range_text.empty() ? "" : "; " + o.range_text) << ")";
    }
    out << "\n";
  }
  return out.str();
}

int run_guarded(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << "pelvimesh " << command << ": " << e.what() << "\n";
    return ExitCode::usage;
  } catch (const LimitError& e) {
    std::cerr << "pelvimesh " << command << ": error: " << e.what() << " (raise it with --" << e.limit() << ")\n";
    return ExitCode::failure;
  } catch (const InputError& e) {
    std::cerr << "pelvimesh " << command << ": error: " << e.what() << "\n";
    return ExitCode::failure;
  } catch (const InternalError& e) {
    std::cerr << "pelvimesh " << command << ": internal error: " << e.what() << "\n";
    return ExitCode::internal;
  } catch (const std::bad_alloc&) {
    std::cerr << "pelvimesh " << command << ": error: out of memory"
              << (activity.empty() ? std::string() : " while " + activity) << "\n";
    return ExitCode::failure;
  } catch (const std::exception& e) {
    std::cerr << "pelvimesh " << command << ": error: " << e.what() << "\n";
    return ExitCode::failure;
  }
}

}  // namespace pm::cli
