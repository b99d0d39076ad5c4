#include "ngf/core/warning.h"

#include <iostream>
#include <mutex>
#include <utility>

namespace ngf {
namespace {

std::mutex& Mutex() {
  static std::mutex* mu = new std::mutex;
  return *mu;
}

WarningHandler& Handler() {
  static WarningHandler* handler = new WarningHandler;
  return *handler;
}

}  // namespace

void Warn(absl::string_view message) {
  std::lock_guard<std::mutex> lock(Mutex());
  const std::string text(message);
  if (Handler()) {
    Handler()(text);
  } else {
    std::cerr << "ngf: warning: " << text << "\n";
  }
}

WarningHandler SetWarningHandler(WarningHandler handler) {
  std::lock_guard<std::mutex> lock(Mutex());
  std::swap(Handler(), handler);
  return handler;
}

}  // namespace ngf
