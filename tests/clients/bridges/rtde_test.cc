// The RTDE framing, recipes and client against the loopback fake controller.
#include "ngf/bridges/rtde.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fake_ur_controller.h"
#include "ngf/core/status.h"

namespace ngf::bridges::rtde {
namespace {

using ::ngf::bridges::testing::FakeUrController;
using ::ngf::bridges::testing::FakeUrOptions;
using ::testing::HasSubstr;

std::string Bytes(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s.push_back(static_cast<char>(b));
  return s;
}

TEST(RtdeBytes, WriterIsBigEndian) {
  ByteWriter w;
  w.U16(0x1234);
  w.U32(0xA1B2C3D4);
  w.I32(-2);
  w.Double(1.0);
  EXPECT_EQ(w.data(), Bytes({0x12, 0x34, 0xA1, 0xB2, 0xC3, 0xD4, 0xFF, 0xFF, 0xFF, 0xFE, 0x3F, 0xF0,
                             0, 0, 0, 0, 0, 0}));
}

TEST(RtdeBytes, ReaderRoundTripsAndRefusesShortReads) {
  ByteWriter w;
  w.U64(0x0102030405060708ULL);
  w.Double(-3.25);
  w.U8(7);
  ByteReader r(w.data());
  uint64_t u = 0;
  double d = 0;
  uint8_t b = 0;
  uint32_t extra = 0;
  ASSERT_TRUE(r.U64(&u) && r.Double(&d) && r.U8(&b));
  EXPECT_EQ(u, 0x0102030405060708ULL);
  EXPECT_EQ(d, -3.25);
  EXPECT_EQ(b, 7);
  EXPECT_FALSE(r.U32(&extra));
  EXPECT_FALSE(r.U8(&b));
}

TEST(RtdePackage, SizeIncludesTheHeader) {
  absl::StatusOr<std::string> p =
      EncodePackage(PackageType::kRequestProtocolVersion, Bytes({0x00, 0x02}));
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(*p, Bytes({0x00, 0x05, 'V', 0x00, 0x02}));
  absl::StatusOr<PackageHeader> h = DecodeHeader(*p);
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(h->size, 5);
  EXPECT_EQ(h->type, 'V');
}

TEST(RtdePackage, HeaderSizesAreChecked) {
  absl::StatusOr<PackageHeader> small = DecodeHeader(Bytes({0x00, 0x02, 'U'}));
  EXPECT_EQ(small.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(small.status().message(), HasSubstr("size 2"));
  EXPECT_THAT(small.status().message(), HasSubstr("DATA_PACKAGE"));
  EXPECT_EQ(DecodeHeader(Bytes({0x00, 0x00, 'U'})).status().code(), absl::StatusCode::kDataLoss);
  absl::StatusOr<PackageHeader> big = DecodeHeader(Bytes({0xEA, 0x60, 'U'}), 16384);
  EXPECT_EQ(big.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(big.status().message(), HasSubstr("60000"));
  EXPECT_THAT(DecodeHeader(Bytes({0x00, 0x03})).status().message(), HasSubstr("truncated"));
  EXPECT_TRUE(DecodeHeader(Bytes({0x00, 0x03, 'S'})).ok());
  EXPECT_THAT(PackageTypeName(42), HasSubstr("42"));
}

TEST(RtdeRecipe, SetupReplyGivesTypesAndSizes) {
  const std::vector<std::string> names = {"timestamp", "actual_TCP_pose", "robot_mode"};
  absl::StatusOr<Recipe> r = ParseSetupReply(
      "\x01"
      "DOUBLE,VECTOR6D,INT32",
      names, true);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->id, 1);
  EXPECT_EQ(r->types,
            (std::vector<FieldType>{FieldType::kDouble, FieldType::kVector6d, FieldType::kInt32}));
  EXPECT_EQ(r->ValueBytes(), 8u + 48u + 4u);
  EXPECT_EQ(r->IndexOf("robot_mode"), 2);
  EXPECT_EQ(r->IndexOf("actual_q"), -1);
}

TEST(RtdeRecipe, NotFoundNamesTheVariable) {
  absl::StatusOr<Recipe> r = ParseSetupReply(
      "\x01"
      "DOUBLE,NOT_FOUND",
      {"timestamp", "actual_TCP_speeed"}, true);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("actual_TCP_speeed"));
  EXPECT_THAT(r.status().message(), HasSubstr("NOT_FOUND"));
}

TEST(RtdeRecipe, InUseAndMalformedReplies) {
  absl::StatusOr<Recipe> in_use = ParseSetupReply(
      "\x02"
      "IN_USE",
      {"input_int_register_24"}, false);
  EXPECT_EQ(in_use.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(in_use.status().message(), HasSubstr("input_int_register_24"));
  EXPECT_EQ(ParseSetupReply("", {"timestamp"}, true).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(ParseSetupReply("\x01"
                            "DOUBLE,DOUBLE",
                            {"timestamp"}, true)
                .status()
                .code(),
            absl::StatusCode::kDataLoss);
  absl::StatusOr<Recipe> bad_type = ParseSetupReply(
      "\x01"
      "QUATERNION",
      {"q"}, true);
  EXPECT_EQ(bad_type.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(bad_type.status().message(), HasSubstr("QUATERNION"));
}

Recipe AllTypesRecipe() {
  Recipe r;
  r.id = 3;
  r.names = {"d", "pose", "i", "u", "b", "u8", "u64", "v6i"};
  r.types = {FieldType::kDouble, FieldType::kVector6d,    FieldType::kInt32,
             FieldType::kUint32, FieldType::kBool,        FieldType::kUint8,
             FieldType::kUint64, FieldType::kVector6Int32};
  return r;
}

TEST(RtdeData, DecodesHandWrittenBigEndianValues) {
  const Recipe recipe = AllTypesRecipe();
  std::string bytes = Bytes({0x40, 0x09, 0x21, 0xFB, 0x54, 0x44, 0x2D, 0x18});  // π
  for (int i = 0; i < 6; ++i) {
    bytes += Bytes({0x3F, 0xF0, 0, 0, 0, 0, 0, 0});  // 1.0
  }
  bytes += Bytes({0xFF, 0xFF, 0xFF, 0xF9});  // -7
  bytes += Bytes({0x00, 0x00, 0x01, 0x00});  // 256
  bytes += Bytes({0x01});
  bytes += Bytes({0xC8});                                    // 200
  bytes += Bytes({0x00, 0x00, 0x00, 0x01, 0, 0, 0, 0x02});   // 2^32 + 2
  for (int i = 0; i < 6; ++i) bytes += Bytes({0, 0, 0, i});  // 0..5
  ASSERT_EQ(bytes.size(), recipe.ValueBytes());
  absl::StatusOr<std::vector<FieldValue>> v = DecodeDataValues(recipe, bytes);
  ASSERT_TRUE(v.ok()) << v.status();
  DataPackage package{3, *v};
  EXPECT_DOUBLE_EQ(*GetField<double>(recipe, package, "d"), 3.141592653589793);
  EXPECT_EQ(*GetField<Vector6d>(recipe, package, "pose"), (Vector6d{1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(*GetField<int32_t>(recipe, package, "i"), -7);
  EXPECT_EQ(*GetField<uint32_t>(recipe, package, "u"), 256u);
  EXPECT_EQ(*GetField<bool>(recipe, package, "b"), true);
  EXPECT_EQ(*GetField<uint8_t>(recipe, package, "u8"), 200);
  EXPECT_EQ(*GetField<uint64_t>(recipe, package, "u64"), (1ULL << 32) + 2);
  EXPECT_EQ((*GetField<std::array<int32_t, 6>>(recipe, package, "v6i"))[5], 5);
  EXPECT_EQ(GetField<double>(recipe, package, "i").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(GetField<double>(recipe, package, "nope").status().code(), absl::StatusCode::kNotFound);

  // Round trip through the encoder (recipe id first).
  absl::StatusOr<std::string> encoded = EncodeDataPayload(recipe, *v);
  ASSERT_TRUE(encoded.ok()) << encoded.status();
  EXPECT_EQ(*encoded, std::string(1, '\x03') + bytes);
}

TEST(RtdeData, TruncatedOrOverlongPayloadIsDataLoss) {
  const Recipe recipe = AllTypesRecipe();
  const std::string full(recipe.ValueBytes(), '\0');
  absl::StatusOr<std::vector<FieldValue>> short_values =
      DecodeDataValues(recipe, full.substr(0, full.size() - 1));
  EXPECT_EQ(short_values.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(short_values.status().message(),
              HasSubstr(absl::StrCat(full.size() - 1, " value bytes")));
  EXPECT_THAT(short_values.status().message(), HasSubstr("recipe 3"));
  EXPECT_EQ(DecodeDataValues(recipe, full + "x").status().code(), absl::StatusCode::kDataLoss);
}

TEST(RtdeData, EncoderChecksTypesAndCount) {
  Recipe recipe;
  recipe.id = 1;
  recipe.names = {"a", "b"};
  recipe.types = {FieldType::kDouble, FieldType::kInt32};
  EXPECT_EQ(EncodeDataPayload(recipe, {1.0}).status().code(), absl::StatusCode::kInvalidArgument);
  absl::StatusOr<std::string> wrong = EncodeDataPayload(recipe, {1.0, 2.0});
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(wrong.status().message(), HasSubstr("'b'"));
}

TEST(RtdeText, MessageRoundTripAndTruncation) {
  const TextMessage m{"protective stop", "controller", 1};
  const std::string bytes = EncodeTextMessage(m);
  absl::StatusOr<TextMessage> back = DecodeTextMessage(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->message, "protective stop");
  EXPECT_EQ(back->source, "controller");
  EXPECT_EQ(back->level, 1);
  EXPECT_EQ(DecodeTextMessage(bytes.substr(0, 5)).status().code(), absl::StatusCode::kDataLoss);
}

std::unique_ptr<RtdeClient> ConnectTo(const FakeUrController& fake, double io_timeout_s = 2) {
  RtdeClientOptions options;
  options.io_timeout_s = io_timeout_s;
  absl::StatusOr<std::unique_ptr<RtdeClient>> client =
      RtdeClient::Connect("127.0.0.1", fake.rtde_port(), 2.0, options);
  EXPECT_TRUE(client.ok()) << client.status();
  return client.ok() ? std::move(*client) : nullptr;
}

TEST(RtdeClient, HandshakeSetupAndStream) {
  FakeUrController fake;
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(client->RequestProtocolVersion().ok());
  EXPECT_EQ(fake.requested_version(), 2);
  absl::StatusOr<ControllerVersion> version = client->GetControllerVersion();
  ASSERT_TRUE(version.ok()) << version.status();
  EXPECT_EQ(version->major, 5u);
  EXPECT_EQ(version->minor, 11u);
  EXPECT_EQ(version->build, 108u);
  // Receive before START: nothing streams.
  EXPECT_EQ(client->Receive(0.05).status().code(), absl::StatusCode::kDeadlineExceeded);
  absl::StatusOr<Recipe> recipe =
      client->SetupOutputs({"timestamp", "actual_TCP_pose", "robot_mode"}, 250);
  ASSERT_TRUE(recipe.ok()) << recipe.status();
  EXPECT_EQ(fake.output_frequency_hz(), 250);
  EXPECT_EQ(fake.output_names(),
            (std::vector<std::string>{"timestamp", "actual_TCP_pose", "robot_mode"}));
  absl::StatusOr<Recipe> inputs = client->SetupInputs({"input_double_register_24"});
  ASSERT_TRUE(inputs.ok()) << inputs.status();
  EXPECT_EQ(inputs->id, 2);
  ASSERT_TRUE(client->Start().ok());
  double last_t = -1;
  for (int i = 0; i < 5; ++i) {
    absl::StatusOr<DataPackage> data = client->Receive(1.0);
    ASSERT_TRUE(data.ok()) << data.status();
    EXPECT_EQ(data->recipe_id, recipe->id);
    const double t = *GetField<double>(*recipe, *data, "timestamp");
    EXPECT_GT(t, last_t);
    last_t = t;
    const Vector6d pose = *GetField<Vector6d>(*recipe, *data, "actual_TCP_pose");
    EXPECT_NEAR(pose[0], 0.4, 1e-12);
    EXPECT_NEAR(pose[3], M_PI, 1e-12);
    EXPECT_EQ(*GetField<int32_t>(*recipe, *data, "robot_mode"), 7);
  }
  EXPECT_TRUE(client->SendInputs(*inputs, {0.5}).ok());
  EXPECT_EQ(client->SendInputs(*recipe, {0.5}).code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(client->Pause().ok());  // the reply arrives among data packages
}

TEST(RtdeClient, RefusedProtocolVersion) {
  FakeUrOptions options;
  options.refuse_protocol_version = true;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  absl::Status s = client->RequestProtocolVersion();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("protocol version 2"));
}

TEST(RtdeClient, NotFoundVariableIsAClearError) {
  FakeUrOptions options;
  options.not_found_variable = "safety_mode";
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(client->RequestProtocolVersion().ok());
  absl::StatusOr<Recipe> r = client->SetupOutputs({"timestamp", "safety_mode"}, 125);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("safety_mode"));
  EXPECT_EQ(client->Start().code(), absl::StatusCode::kFailedPrecondition);  // no recipe
}

TEST(RtdeClient, InUseInputIsAClearError) {
  FakeUrOptions options;
  options.in_use_variable = "input_int_register_24";
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  absl::StatusOr<Recipe> r = client->SetupInputs({"input_int_register_24"});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.status().message(), HasSubstr("IN_USE"));
}

TEST(RtdeClient, RequestArgumentsAreValidatedLocally) {
  FakeUrController fake;
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  EXPECT_EQ(client->SetupOutputs({"timestamp"}, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client->SetupOutputs({"timestamp"}, 1000).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client->SetupOutputs({"a,b"}, 125).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client->SetupOutputs({}, 125).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client->SetupOutputs({std::string(3000, 'x')}, 125).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(RtdeClient, TextMessagesBeforeRepliesAreKept) {
  FakeUrOptions options;
  options.text_message_before_replies = true;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(client->RequestProtocolVersion().ok());
  EXPECT_EQ(client->last_message().message, "fake says hello");
  EXPECT_EQ(client->last_message().source, "fake_ur");
}

TEST(RtdeClient, SilentControllerTimesOut) {
  FakeUrOptions options;
  options.ignore_requests = true;
  FakeUrController fake(options);
  auto client = ConnectTo(fake, /*io_timeout_s=*/0.2);
  ASSERT_NE(client, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  absl::Status s = client->RequestProtocolVersion();
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(s.message(), HasSubstr("REQUEST_PROTOCOL_VERSION"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

// Runs the handshake and START with the UR output recipe.
absl::StatusOr<Recipe> StartStream(RtdeClient& client) {
  NGF_RETURN_IF_ERROR(client.RequestProtocolVersion());
  NGF_ASSIGN_OR_RETURN(Recipe recipe, client.SetupOutputs(UrOutputVariables(), 125));
  NGF_RETURN_IF_ERROR(client.Start());
  return recipe;
}

// Receives until the first error (at most 2 s).
absl::Status ReceiveUntilError(RtdeClient& client, int* received) {
  *received = 0;
  for (int i = 0; i < 250; ++i) {
    absl::StatusOr<DataPackage> data = client.Receive(1.0);
    if (!data.ok()) return data.status();
    ++*received;
  }
  return absl::OkStatus();
}

TEST(RtdeClient, MalformedSmallSizeIsDataLoss) {
  FakeUrOptions options;
  options.malformed_after_packages = 3;
  options.malformed_size = 2;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(StartStream(*client).ok());
  int received = 0;
  absl::Status s = ReceiveUntilError(*client, &received);
  EXPECT_EQ(received, 3);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(s.message(), HasSubstr("size 2"));
}

TEST(RtdeClient, OversizedPackageIsDataLossWithoutReadingIt) {
  FakeUrOptions options;
  options.malformed_after_packages = 2;
  options.malformed_size = 60000;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(StartStream(*client).ok());
  int received = 0;
  absl::Status s = ReceiveUntilError(*client, &received);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(s.message(), HasSubstr("60000"));
}

TEST(RtdeClient, UnknownRecipeIdIsDataLoss) {
  FakeUrOptions options;
  options.unknown_recipe_after_packages = 4;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(StartStream(*client).ok());
  int received = 0;
  absl::Status s = ReceiveUntilError(*client, &received);
  EXPECT_EQ(received, 4);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(s.message(), HasSubstr("unknown recipe id 9"));
}

TEST(RtdeClient, DroppedConnectionIsUnavailable) {
  FakeUrOptions options;
  options.drop_after_packages = 5;
  FakeUrController fake(options);
  auto client = ConnectTo(fake);
  ASSERT_NE(client, nullptr);
  ASSERT_TRUE(StartStream(*client).ok());
  int received = 0;
  absl::Status s = ReceiveUntilError(*client, &received);
  EXPECT_EQ(received, 5);
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
}

TEST(RtdeClient, ConnectToClosedPortIsUnavailable) {
  uint16_t port = 0;
  {
    FakeUrController fake;  // a port that was just free
    port = fake.rtde_port();
  }
  absl::StatusOr<std::unique_ptr<RtdeClient>> client =
      RtdeClient::Connect("127.0.0.1", port, 1.0, {});
  EXPECT_EQ(client.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(client.status().message(), HasSubstr(absl::StrCat(port)));
}

}  // namespace
}  // namespace ngf::bridges::rtde
