#pragma once
// A minimal JSON writer for summary files: objects, arrays, strings (escaped), numbers
// (round-trip doubles; NaN/Inf become null, which JSON can carry), booleans and null.
// Usage: w.begin_object(); w.key("a"); w.value(1.0); w.end_object(); w.str().
#include <cstdint>
#include <string>
#include <vector>

namespace kdem {

class JsonWriter {
 public:
  explicit JsonWriter(int indent = 2) : indent_(indent) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);

  JsonWriter& value(const std::string& s);
  JsonWriter& value(const char* s) { return value(std::string(s)); }
  JsonWriter& value(double d);
  JsonWriter& value(long long i);
  JsonWriter& value(int i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(long i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(unsigned i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(unsigned long i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(unsigned long long i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(bool b);
  JsonWriter& null();

  // The document; throws std::logic_error if objects/arrays are still open.
  std::string str() const;

  static std::string escape(const std::string& s);  // with the surrounding quotes

 private:
  void before_value();
  void newline();
  struct Level {
    bool object;
    int count;
    bool key_pending;
  };
  std::vector<Level> stack_;
  std::string out_;
  int indent_;
  bool done_ = false;
};

}  // namespace kdem
