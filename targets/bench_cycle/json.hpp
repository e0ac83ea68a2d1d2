// A small JSON writer for the report: objects and arrays nest, it places the
// commas and escapes the strings; a non-finite number is written as null.
// Members of the outer two levels go on lines of their own (one row of the
// report per line), deeper ones inline.
#pragma once

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

namespace bench {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out) : out_(out) {}

  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }
  JsonWriter& key(const std::string& k) {
    separate();
    string(k);
    out_ << ": ";
    after_key_ = true;
    return *this;
  }
  JsonWriter& value(const std::string& s) {
    separate();
    string(s);
    return *this;
  }
  JsonWriter& value(const char* s) { return value(std::string(s)); }
  JsonWriter& value(double v) {
    separate();
    out_ << number(v);
    return *this;
  }
  // A value that is already JSON (a file another tool wrote), copied verbatim.
  JsonWriter& raw(const std::string& json) {
    separate();
    out_ << json;
    return *this;
  }
  JsonWriter& null() {
    separate();
    out_ << "null";
    return *this;
  }
  template <typename T>
  JsonWriter& field(const std::string& k, const T& v) {
    return key(k).value(v);
  }
  template <typename T>
  JsonWriter& array(const std::string& k, const std::vector<T>& values) {
    key(k).begin_array();
    for (const T& v : values) value(double(v));
    return end_array();
  }

  // Integral values as integers, others with 6 significant digits.
  static std::string number(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[64];
    std::snprintf(buf, sizeof buf, v == std::floor(v) && std::fabs(v) < 1e15 ? "%.0f" : "%.6g", v);
    return buf;
  }

 private:
  bool on_lines() const { return open_.size() <= 2; }
  void indent() { out_ << '\n' << std::string(2 * open_.size(), ' '); }
  void separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (open_.empty()) return;
    if (!open_.back()) out_ << (on_lines() ? "," : ", ");
    if (on_lines()) indent();
    open_.back() = false;
  }
  JsonWriter& open(char bracket) {
    separate();
    out_ << bracket;
    open_.push_back(true);
    return *this;
  }
  JsonWriter& close(char bracket) {
    const bool lines = on_lines(), empty = open_.back();
    open_.pop_back();
    if (lines && !empty) indent();
    out_ << bracket;
    if (open_.empty()) out_ << '\n';
    return *this;
  }
  void string(const std::string& s) {
    out_ << '"';
    for (char c : s) {
      if (c == '"' || c == '\\') out_ << '\\' << c;
      else out_ << (static_cast<unsigned char>(c) < 0x20 ? ' ' : c);
    }
    out_ << '"';
  }

  std::ostream& out_;
  std::vector<bool> open_;  // per open container: no member written yet
  bool after_key_ = false;
};

}  // namespace bench
