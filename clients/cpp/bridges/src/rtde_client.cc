// RtdeClient: the request/reply state machine over the framing in rtde.cc.
#include <chrono>
#include <cmath>
#include <utility>

#include "absl/strings/str_join.h"
#include "ngf/bridges/rtde.h"
#include "ngf/core/status.h"

namespace ngf::bridges::rtde {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsUntil(Clock::time_point deadline) {
  return std::chrono::duration<double>(deadline - Clock::now()).count();
}

// A timeout or a closed peer in the middle of a package leaves the stream unframed.
absl::Status MidPackage(const absl::Status& status, absl::string_view what) {
  if (absl::IsDeadlineExceeded(status)) {
    return DataLoss("RTDE ", what, " truncated: ", status.message());
  }
  return Annotate(status, absl::StrCat("RTDE ", what));
}

}  // namespace

absl::StatusOr<std::unique_ptr<RtdeClient>> RtdeClient::Connect(const std::string& host,
                                                                uint16_t port, double timeout_s,
                                                                const RtdeClientOptions& options) {
  NGF_ASSIGN_OR_RETURN(TcpSocket socket, TcpSocket::Connect(host, port, timeout_s));
  return std::make_unique<RtdeClient>(std::move(socket), options);
}

RtdeClient::RtdeClient(TcpSocket socket, const RtdeClientOptions& options)
    : socket_(std::move(socket)), options_(options) {}

absl::Status RtdeClient::SendPackage(PackageType type, absl::string_view payload) {
  NGF_ASSIGN_OR_RETURN(const std::string bytes, EncodePackage(type, payload));
  return Annotate(socket_.WriteAll(bytes, options_.io_timeout_s),
                  absl::StrCat("sending RTDE ", PackageTypeName(static_cast<uint8_t>(type))));
}

absl::StatusOr<Package> RtdeClient::ReadPackage(double timeout_s) {
  NGF_ASSIGN_OR_RETURN(const bool ready, socket_.WaitReadable(timeout_s));
  if (!ready) {
    return absl::DeadlineExceededError(absl::StrCat("no RTDE package within ", timeout_s, " s"));
  }
  std::string header_bytes;
  absl::Status read = socket_.ReadExact(kHeaderSize, options_.io_timeout_s, &header_bytes);
  if (!read.ok()) return MidPackage(read, "package header");
  NGF_ASSIGN_OR_RETURN(const PackageHeader header,
                       DecodeHeader(header_bytes, options_.max_package_size));
  Package package;
  package.type = header.type;
  read = socket_.ReadExact(header.size - kHeaderSize, options_.io_timeout_s, &package.payload);
  if (!read.ok()) {
    return MidPackage(read, absl::StrCat(PackageTypeName(header.type), " payload of ",
                                         header.size - kHeaderSize, " bytes"));
  }
  return package;
}

absl::StatusOr<std::string> RtdeClient::Request(PackageType type, absl::string_view payload) {
  NGF_RETURN_IF_ERROR(SendPackage(type, payload));
  const Clock::time_point deadline =
      Clock::now() + std::chrono::microseconds(static_cast<int64_t>(options_.io_timeout_s * 1e6));
  const std::string name = PackageTypeName(static_cast<uint8_t>(type));
  while (true) {
    absl::StatusOr<Package> package = ReadPackage(std::max(0.0, SecondsUntil(deadline)));
    if (absl::IsDeadlineExceeded(package.status())) {
      std::string msg =
          absl::StrCat("no reply to RTDE ", name, " within ", options_.io_timeout_s, " s");
      if (!last_message_.message.empty()) {
        absl::StrAppend(&msg, " (last controller message: '", last_message_.message, "')");
      }
      return absl::DeadlineExceededError(msg);
    }
    if (!package.ok()) return Annotate(package.status(), absl::StrCat("awaiting reply to ", name));
    if (package->type == static_cast<uint8_t>(type)) return std::move(package->payload);
    if (package->type == static_cast<uint8_t>(PackageType::kTextMessage)) {
      NGF_ASSIGN_OR_RETURN(last_message_, DecodeTextMessage(package->payload));
    } else if (package->type != static_cast<uint8_t>(PackageType::kDataPackage)) {
      return DataLoss("unexpected RTDE ", PackageTypeName(package->type), " awaiting reply to ",
                      name);
    }
  }
}

absl::Status RtdeClient::ExpectAccepted(PackageType type, absl::string_view what) {
  NGF_ASSIGN_OR_RETURN(const std::string reply, Request(type, ""));
  ByteReader r(reply);
  uint8_t accepted = 0;
  if (!r.U8(&accepted)) {
    return DataLoss("RTDE reply to ", PackageTypeName(static_cast<uint8_t>(type)), " is empty");
  }
  if (accepted == 0) return FailedPrecondition("the controller refused RTDE ", what);
  return absl::OkStatus();
}

absl::Status RtdeClient::RequestProtocolVersion(uint16_t version) {
  ByteWriter w;
  w.U16(version);
  NGF_ASSIGN_OR_RETURN(const std::string reply,
                       Request(PackageType::kRequestProtocolVersion, w.data()));
  ByteReader r(reply);
  uint8_t accepted = 0;
  if (!r.U8(&accepted)) return DataLoss("RTDE reply to REQUEST_PROTOCOL_VERSION is empty");
  if (accepted == 0) {
    return FailedPrecondition("the controller refused RTDE protocol version ", version);
  }
  return absl::OkStatus();
}

absl::StatusOr<ControllerVersion> RtdeClient::GetControllerVersion() {
  NGF_ASSIGN_OR_RETURN(const std::string reply, Request(PackageType::kGetUrControlVersion, ""));
  ByteReader r(reply);
  ControllerVersion v;
  if (!r.U32(&v.major) || !r.U32(&v.minor) || !r.U32(&v.bugfix) || !r.U32(&v.build)) {
    return DataLoss("RTDE controller version reply has ", reply.size(), " bytes, expected 16");
  }
  return v;
}

absl::StatusOr<Recipe> RtdeClient::SetupOutputs(const std::vector<std::string>& names,
                                                double frequency_hz) {
  if (!std::isfinite(frequency_hz) || frequency_hz <= 0 || frequency_hz > 500) {
    return InvalidArgument("RTDE output frequency ", frequency_hz, " Hz is not in (0, 500]");
  }
  NGF_RETURN_IF_ERROR(CheckVariableNames(names));
  ByteWriter w;
  w.Double(frequency_hz);
  w.Bytes(absl::StrJoin(names, ","));
  NGF_ASSIGN_OR_RETURN(const std::string reply, Request(PackageType::kSetupOutputs, w.data()));
  NGF_ASSIGN_OR_RETURN(Recipe recipe, ParseSetupReply(reply, names, /*outputs=*/true));
  outputs_[recipe.id] = recipe;
  return recipe;
}

absl::StatusOr<Recipe> RtdeClient::SetupInputs(const std::vector<std::string>& names) {
  NGF_RETURN_IF_ERROR(CheckVariableNames(names));
  NGF_ASSIGN_OR_RETURN(const std::string reply,
                       Request(PackageType::kSetupInputs, absl::StrJoin(names, ",")));
  NGF_ASSIGN_OR_RETURN(Recipe recipe, ParseSetupReply(reply, names, /*outputs=*/false));
  inputs_[recipe.id] = recipe;
  return recipe;
}

absl::Status RtdeClient::Start() {
  if (outputs_.empty() && inputs_.empty()) {
    return FailedPrecondition("RTDE START before any recipe was set up");
  }
  return ExpectAccepted(PackageType::kStart, "START");
}

absl::Status RtdeClient::Pause() { return ExpectAccepted(PackageType::kPause, "PAUSE"); }

absl::Status RtdeClient::SendInputs(const Recipe& recipe, const std::vector<FieldValue>& values) {
  if (inputs_.count(recipe.id) == 0) {
    return FailedPrecondition("RTDE input recipe ", recipe.id, " was not set up");
  }
  NGF_ASSIGN_OR_RETURN(const std::string payload, EncodeDataPayload(recipe, values));
  return SendPackage(PackageType::kDataPackage, payload);
}

const Recipe* RtdeClient::output_recipe(uint8_t id) const {
  auto it = outputs_.find(id);
  return it == outputs_.end() ? nullptr : &it->second;
}

absl::StatusOr<DataPackage> RtdeClient::Receive(double timeout_s) {
  const Clock::time_point deadline =
      Clock::now() +
      std::chrono::microseconds(static_cast<int64_t>(std::max(0.0, timeout_s) * 1e6));
  while (true) {
    NGF_ASSIGN_OR_RETURN(Package package, ReadPackage(std::max(0.0, SecondsUntil(deadline))));
    if (package.type == static_cast<uint8_t>(PackageType::kTextMessage)) {
      NGF_ASSIGN_OR_RETURN(last_message_, DecodeTextMessage(package.payload));
      continue;
    }
    if (package.type != static_cast<uint8_t>(PackageType::kDataPackage)) {
      return DataLoss("unexpected RTDE ", PackageTypeName(package.type), " in the data stream");
    }
    ByteReader r(package.payload);
    DataPackage data;
    if (!r.U8(&data.recipe_id)) return DataLoss("RTDE data package without a recipe id");
    const Recipe* recipe = output_recipe(data.recipe_id);
    if (recipe == nullptr) {
      std::vector<int> known;
      for (const auto& [id, unused] : outputs_) known.push_back(id);
      return DataLoss("RTDE data package with unknown recipe id ", data.recipe_id,
                      " (set-up output recipes: ", absl::StrJoin(known, ","), ")");
    }
    NGF_ASSIGN_OR_RETURN(data.values, DecodeDataValues(*recipe, r.Rest()));
    return data;
  }
}

}  // namespace ngf::bridges::rtde
