#pragma once

#include <google/protobuf/message.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace aurora::config {

// Bad configuration: the message names the file, the line, the field and what is allowed.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses protobuf text into `message`, strictly: a syntax error, an unknown field, a field
// given twice, a missing required field or a value outside its (aurora.config.rule) range is
// a ConfigError. `source_name` stands for the file in messages ("camera.pbtxt:12: ...").
// If the text has a `# proto-message: NAME` header, NAME must be the message's type.
// @throws ConfigError
void ParseConfigText(const std::string& text, const std::string& source_name,
                     google::protobuf::Message* message);

// Reads and parses a config file. @throws ConfigError (also for a missing/unreadable file).
void LoadConfigFile(const std::string& path, google::protobuf::Message* message);

template <class Options>
Options LoadConfig(const std::string& path) {
  Options options;
  LoadConfigFile(path, &options);
  return options;
}

// Loads a file whose type is named by its `# proto-message:` header (for tools and for the
// test that loads every shipped config). @throws ConfigError
std::unique_ptr<google::protobuf::Message> LoadConfigFileByHeader(const std::string& path);

// The type named by a `# proto-message:` header line in `text`, or "" when there is none.
std::string ProtoMessageHeader(const std::string& text);

// A path in a config file is relative to that file's folder (absolute paths stay).
std::string ResolveConfigPath(const std::string& config_file, const std::string& path);

}  // namespace aurora::config
