#include "ngf/server/server_flags.h"

#include <cstdlib>
#include <iostream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/server/server.h"

namespace ngf::server {
namespace {

template <typename T>
absl::Status ParseInt(const std::string& flag, const std::string& value, T* out) {
  int64_t v = 0;
  if (!absl::SimpleAtoi(value, &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, ": '", io::EscapeForMessage(value), "' is not an integer"));
  }
  *out = static_cast<T>(v);
  if (static_cast<int64_t>(*out) != v) {
    return absl::InvalidArgumentError(absl::StrCat("--", flag, ": ", v, " is out of range"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadToken(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path, 4096));
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) {
    text.pop_back();
  }
  if (text.empty())
    return absl::InvalidArgumentError(absl::StrCat("--token-file: ", path, " is empty"));
  return text;
}

}  // namespace

std::string ServerUsage() {
  return "usage: ngf-server [--address HOST:PORT] [--workers N] [--state-dir DIR]\n"
         "                  [--max-scenes N] [--max-scene-bytes B] [--max-image-pixels P]\n"
         "                  [--max-receive-bytes B] [--token-file FILE] [--tls-cert FILE\n"
         "                  --tls-key FILE] [--graspness-model FILE.onnx] [--quiet]\n"
         "                  [--shutdown-grace S]\n"
         "Serves ngf.v1.Ngf (proto/ngf/v1/ngf.proto), grpc.health.v1 and reflection.\n"
         "The bearer token comes from --token-file or the NGF_SERVER_TOKEN environment.\n";
}

absl::StatusOr<ServerConfig> ParseServerFlags(const std::vector<std::string>& args) {
  ServerConfig c;
  std::string token_file;
  for (size_t i = 0; i < args.size(); ++i) {
    absl::string_view flag = args[i];
    if (!absl::ConsumePrefix(&flag, "--")) {
      return absl::InvalidArgumentError(
          absl::StrCat("unexpected argument '", io::EscapeForMessage(args[i]), "'"));
    }
    std::string a(flag);
    std::string value;
    const size_t eq = a.find('=');
    const bool boolean = a == "quiet";
    if (eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
    } else if (!boolean) {
      if (i + 1 >= args.size())
        return absl::InvalidArgumentError(absl::StrCat("--", a, ": needs a value"));
      value = args[++i];
    }
    if (a == "address") {
      c.address = value;
    } else if (a == "workers") {
      NGF_RETURN_IF_ERROR(ParseInt(a, value, &c.workers));
    } else if (a == "max-scenes") {
      NGF_RETURN_IF_ERROR(ParseInt(a, value, &c.max_scenes));
    } else if (a == "max-scene-bytes") {
      NGF_RETURN_IF_ERROR(ParseInt(a, value, &c.max_scene_bytes));
    } else if (a == "max-image-pixels") {
      NGF_RETURN_IF_ERROR(ParseInt(a, value, &c.max_image_pixels));
    } else if (a == "max-receive-bytes") {
      NGF_RETURN_IF_ERROR(ParseInt(a, value, &c.max_receive_bytes));
    } else if (a == "state-dir") {
      c.state_dir = value;
    } else if (a == "token-file") {
      token_file = value;
    } else if (a == "tls-cert") {
      c.tls_cert_file = value;
    } else if (a == "tls-key") {
      c.tls_key_file = value;
    } else if (a == "graspness-model") {
      c.graspness_model = value;
    } else if (a == "quiet") {
      c.log_requests = false;
    } else if (a == "shutdown-grace") {
      if (!absl::SimpleAtod(value, &c.shutdown_grace_s)) {
        return absl::InvalidArgumentError(
            absl::StrCat("--shutdown-grace: '", io::EscapeForMessage(value), "' is not a number"));
      }
    } else {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", io::EscapeForMessage(a)));
    }
  }
  if (!token_file.empty()) {
    NGF_ASSIGN_OR_RETURN(c.token, ReadToken(token_file));
  } else if (const char* env = std::getenv("NGF_SERVER_TOKEN"); env != nullptr && *env) {
    c.token = env;
  }
  if (auto s = c.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("ngf-server: ", s.message()));
  }
  return c;
}

int ServerMain(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  for (const std::string& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << ServerUsage();
      return 0;
    }
  }
  auto config = ParseServerFlags(args);
  if (!config.ok()) {
    std::cerr << "error: " << config.status().message() << "\n" << ServerUsage();
    return 2;
  }
  if (absl::Status s = RunServerUntilSignal(*config); !s.ok()) {
    std::cerr << "error: " << s.message() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace ngf::server
