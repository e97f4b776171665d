#include "common/config/config_loader.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <vector>

#include "common/proto/field_rules.pb.h"

namespace aurora::config {
namespace {

namespace pb = google::protobuf;

// Collects the parser's errors with 1-based line numbers.
class CollectingErrors : public pb::io::ErrorCollector {
 public:
  explicit CollectingErrors(std::string source) : source_(std::move(source)) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    std::ostringstream out;
    out << source_ << ":" << line + 1 << ":" << column + 1 << ": " << message;
    errors_.push_back(out.str());
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string source_;
  std::vector<std::string> errors_;
};

std::string FormatNumber(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// "allowed range [0.5, 60] s", "one of SIM, LEAP", "" when nothing is said.
std::string Allowed(const pb::FieldDescriptor& field, const FieldRule& rule) {
  if (field.cpp_type() == pb::FieldDescriptor::CPPTYPE_ENUM) {
    std::string names;
    const pb::EnumDescriptor& e = *field.enum_type();
    for (int i = 0; i < e.value_count(); ++i) {
      if (e.value(i)->number() == 0) continue;  // *_UNSPECIFIED
      if (!names.empty()) names += ", ";
      names += e.value(i)->name();
    }
    return "one of " + names;
  }
  if (!rule.has_min() && !rule.has_max()) return "";
  std::string out = "allowed range ";
  out += rule.has_min() ? "[" + FormatNumber(rule.min()) : "(-inf";
  out += ", ";
  out += rule.has_max() ? FormatNumber(rule.max()) + "]" : "+inf)";
  if (rule.has_unit()) out += " " + rule.unit();
  return out;
}

double NumericValue(const pb::Message& msg, const pb::FieldDescriptor& field, int index) {
  const pb::Reflection& r = *msg.GetReflection();
  const bool rep = field.is_repeated();
  switch (field.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return rep ? r.GetRepeatedInt32(msg, &field, index) : r.GetInt32(msg, &field);
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r.GetRepeatedInt64(msg, &field, index)
                                     : r.GetInt64(msg, &field));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r.GetRepeatedUInt32(msg, &field, index) : r.GetUInt32(msg, &field);
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r.GetRepeatedUInt64(msg, &field, index)
                                     : r.GetUInt64(msg, &field));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r.GetRepeatedFloat(msg, &field, index) : r.GetFloat(msg, &field);
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r.GetRepeatedDouble(msg, &field, index) : r.GetDouble(msg, &field);
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

bool IsNumeric(const pb::FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
    case pb::FieldDescriptor::CPPTYPE_INT64:
    case pb::FieldDescriptor::CPPTYPE_UINT32:
    case pb::FieldDescriptor::CPPTYPE_UINT64:
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return true;
    default:
      return false;
  }
}

// Walks a parsed message and checks every field's rule. `line` is the 1-based line of the
// message itself (where a missing field would have to go).
class RuleChecker {
 public:
  explicit RuleChecker(std::string source) : source_(std::move(source)) {}

  void Check(const pb::Message& msg, const pb::TextFormat::ParseInfoTree* tree,
             const std::string& path, int line) {
    const pb::Descriptor& d = *msg.GetDescriptor();
    const pb::Reflection& r = *msg.GetReflection();
    for (int i = 0; i < d.field_count(); ++i) {
      const pb::FieldDescriptor& field = *d.field(i);
      const FieldRule& rule = field.options().GetExtension(aurora::config::rule);
      const std::string name = path.empty() ? field.name() : path + "." + field.name();
      if (field.is_repeated()) {
        for (int k = 0; k < r.FieldSize(msg, &field); ++k) {
          CheckValue(msg, field, rule, tree, name + "[" + std::to_string(k) + "]", k, line);
        }
        continue;
      }
      if (!r.HasField(msg, &field)) {
        if (rule.required()) {
          const std::string allowed = Allowed(field, rule);
          Error(line, "missing required field '" + name + "'" +
                          (allowed.empty() ? "" : " (" + allowed + ")"));
        }
        continue;
      }
      CheckValue(msg, field, rule, tree, name, -1, line);
    }
  }

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  void CheckValue(const pb::Message& msg, const pb::FieldDescriptor& field, const FieldRule& rule,
                  const pb::TextFormat::ParseInfoTree* tree, const std::string& name, int index,
                  int parent_line) {
    int line = parent_line;
    if (tree != nullptr) {
      const pb::TextFormat::ParseLocation loc = tree->GetLocation(&field, index);
      if (loc.line >= 0) line = loc.line + 1;
    }
    const pb::Reflection& r = *msg.GetReflection();
    if (field.cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      const pb::Message& sub =
          index < 0 ? r.GetMessage(msg, &field) : r.GetRepeatedMessage(msg, &field, index);
      Check(sub, tree != nullptr ? tree->GetTreeForNested(&field, index) : nullptr, name, line);
      return;
    }
    if (field.cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING && rule.non_empty()) {
      const std::string v =
          index < 0 ? r.GetString(msg, &field) : r.GetRepeatedString(msg, &field, index);
      if (v.empty()) Error(line, "field '" + name + "' must not be empty");
      return;
    }
    if (field.cpp_type() == pb::FieldDescriptor::CPPTYPE_ENUM && index < 0 &&
        r.GetEnumValue(msg, &field) == 0) {
      Error(line, "field '" + name + "' is unspecified (" + Allowed(field, rule) + ")");
      return;
    }
    if (!IsNumeric(field) || (!rule.has_min() && !rule.has_max())) return;
    const double v = NumericValue(msg, field, index);
    if (std::isnan(v) || (rule.has_min() && v < rule.min()) || (rule.has_max() && v > rule.max())) {
      Error(line, "field '" + name + "' = " + FormatNumber(v) + " is out of range (" +
                      Allowed(field, rule) + ")");
    }
  }

  void Error(int line, const std::string& what) {
    errors_.push_back(source_ + ":" + std::to_string(line) + ": " + what);
  }

  std::string source_;
  std::vector<std::string> errors_;
};

// The enum type of the first field called `name` in `d` or in the messages it holds.
const pb::EnumDescriptor* FindEnumField(const pb::Descriptor& d, const std::string& name,
                                        int depth = 0) {
  if (depth > 8) return nullptr;
  for (int i = 0; i < d.field_count(); ++i) {
    const pb::FieldDescriptor& f = *d.field(i);
    if (f.name() == name && f.enum_type() != nullptr) return f.enum_type();
    if (f.message_type() != nullptr) {
      if (const pb::EnumDescriptor* e = FindEnumField(*f.message_type(), name, depth + 1)) return e;
    }
  }
  return nullptr;
}

// Makes protobuf's parse errors say what is allowed: the known field names for an unknown
// field; for an unknown enum value, the allowed values and the line the value is on
// (protobuf reports the token after it, which may be on the next line).
std::string ExplainParseError(const std::string& error, const std::string& text,
                              const std::string& source, const pb::Descriptor& root) {
  static const std::regex kUnknownField("Message type \"([A-Za-z0-9_.]+)\" has no field named");
  static const std::regex kUnknownEnum(
      R"re(:(\d+):\d+: Unknown enumeration value of "([^"]+)" for field "([A-Za-z0-9_]+)")re");
  std::smatch m;
  if (std::regex_search(error, m, kUnknownField)) {
    const pb::Descriptor* d = pb::DescriptorPool::generated_pool()->FindMessageTypeByName(m[1]);
    if (d == nullptr) return error;
    std::string names;
    for (int i = 0; i < d->field_count(); ++i) {
      if (!names.empty()) names += ", ";
      names += d->field(i)->name();
    }
    return error + " Known fields: " + names + ".";
  }
  if (std::regex_search(error, m, kUnknownEnum)) {
    const int reported_line = std::stoi(m[1]);
    const std::string value = m[2];
    const std::string field_name = m[3];
    int line = reported_line;
    const std::regex on_line("\\b" + field_name + "\\s*:\\s*" + value + "\\b");
    std::istringstream in(text);
    std::string l;
    for (int n = 1; n <= reported_line && std::getline(in, l); ++n) {
      if (std::regex_search(l, on_line)) line = n;
    }
    std::string allowed;
    if (const pb::EnumDescriptor* e = FindEnumField(root, field_name)) {
      for (int i = 0; i < e->value_count(); ++i) {
        if (e->value(i)->number() == 0) continue;
        allowed += (allowed.empty() ? "" : ", ") + e->value(i)->name();
      }
    }
    return source + ":" + std::to_string(line) + ": unknown value '" + value + "' for field '" +
           field_name + "'" + (allowed.empty() ? "" : " (one of " + allowed + ")");
  }
  return error;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) {
    if (!out.empty()) out += "\n";
    out += l;
  }
  return out;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read config file (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string ProtoMessageHeader(const std::string& text) {
  static const std::regex kHeader(R"(^#\s*proto-message:\s*([A-Za-z0-9_.]+)\s*$)");
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, kHeader)) return m[1];
    if (!line.empty() && line[0] != '#') break;  // the header is in the leading comments
  }
  return "";
}

void ParseConfigText(const std::string& text, const std::string& source_name,
                     google::protobuf::Message* message) {
  const std::string header = ProtoMessageHeader(text);
  const std::string expected = message->GetDescriptor()->full_name();
  if (!header.empty() && header != expected) {
    throw ConfigError(source_name + ":1: this file holds a " + header +
                      " (its proto-message header) but a " + expected + " was expected");
  }
  CollectingErrors errors(source_name);
  pb::TextFormat::Parser parser;
  pb::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  parser.AllowPartialMessage(true);  // "required" is ours to check, with better messages
  if (!parser.ParseFromString(text, message) || !errors.errors().empty()) {
    std::vector<std::string> lines;
    for (const std::string& e : errors.errors()) {
      lines.push_back(ExplainParseError(e, text, source_name, *message->GetDescriptor()));
    }
    if (lines.empty()) lines.push_back(source_name + ": syntax error");
    throw ConfigError(Join(lines));
  }
  RuleChecker checker(source_name);
  checker.Check(*message, &tree, "", 1);
  if (!checker.errors().empty()) throw ConfigError(Join(checker.errors()));
}

void LoadConfigFile(const std::string& path, google::protobuf::Message* message) {
  ParseConfigText(ReadFile(path), path, message);
}

std::unique_ptr<google::protobuf::Message> LoadConfigFileByHeader(const std::string& path) {
  const std::string text = ReadFile(path);
  const std::string header = ProtoMessageHeader(text);
  if (header.empty()) {
    throw ConfigError(path + ":1: no '# proto-message: <type>' header names the config type");
  }
  const pb::Descriptor* d = pb::DescriptorPool::generated_pool()->FindMessageTypeByName(header);
  if (d == nullptr) throw ConfigError(path + ":1: unknown config type '" + header + "'");
  std::unique_ptr<pb::Message> message(
      pb::MessageFactory::generated_factory()->GetPrototype(d)->New());
  ParseConfigText(text, path, message.get());
  return message;
}

std::string ResolveConfigPath(const std::string& config_file, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  const std::string::size_type slash = config_file.rfind('/');
  if (slash == std::string::npos) return path;
  return config_file.substr(0, slash + 1) + path;
}

}  // namespace aurora::config
