// Bearer-token auth and TLS with a certificate the test makes.
#include <cstdlib>
#include <filesystem>

#include "server_fixture.h"

namespace ngf::server::testing {
namespace {

TEST(ServerAuthTest, MissingOrWrongTokenIsUnauthenticated) {
  ServerConfig c = TestConfig();
  c.token = "s3cret-token";
  auto server = NgfServer::Start(c);
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->port();

  auto none = ClientFor(port);
  auto st = none->ListScenes().status();
  EXPECT_EQ(st.code(), absl::StatusCode::kUnauthenticated) << st;
  EXPECT_THAT(std::string(st.message()), ::testing::HasSubstr("authorization"));
  EXPECT_EQ(none->CreateScene(SmallScene("x")).status().code(), absl::StatusCode::kUnauthenticated);

  client::ClientOptions wrong;
  wrong.token = "s3cret-tokem";
  EXPECT_EQ(ClientFor(port, wrong)->ListScenes().status().code(),
            absl::StatusCode::kUnauthenticated);
  client::ClientOptions longer;
  longer.token = "s3cret-token2";
  EXPECT_EQ(ClientFor(port, longer)->ListScenes().status().code(),
            absl::StatusCode::kUnauthenticated);

  client::ClientOptions right;
  right.token = "s3cret-token";
  auto ok = ClientFor(port, right);
  EXPECT_TRUE(ok->CreateScene(SmallScene("x")).ok());
  auto list = ok->ListScenes();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->scenes_size(), 1);  // the refused CreateScene made nothing
}

// A self-signed certificate for localhost / 127.0.0.1 made with the openssl command.
bool MakeCertificate(const std::string& dir) {
  const std::string cmd = absl::StrCat(
      "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 ",
      "-subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout ", dir,
      "/key.pem -out ", dir, "/cert.pem >/dev/null 2>&1");
  return std::system(cmd.c_str()) == 0;
}

TEST(ServerTlsTest, TlsWithTheRightRootsAndNotWithout) {
  const std::string dir = ::ngf::testing::MakeTempDir();
  ASSERT_TRUE(MakeCertificate(dir)) << "openssl failed (scripts/setup.sh installs it)";
  ServerConfig c = TestConfig();
  c.tls_cert_file = dir + "/cert.pem";
  c.tls_key_file = dir + "/key.pem";
  auto server = NgfServer::Start(c);
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->port();

  client::ClientOptions tls;
  tls.tls_ca_file = dir + "/cert.pem";
  auto secure = ClientFor(port, tls);
  auto created = secure->CreateScene(SmallScene("x"));
  EXPECT_TRUE(created.ok()) << created.status();

  client::ClientOptions plain;  // plaintext to a TLS port
  plain.max_attempts = 1;
  plain.deadline_s = 5;
  EXPECT_FALSE(ClientFor(port, plain)->ListScenes().ok());

  // A client trusting another certificate refuses the server.
  const std::string other = ::ngf::testing::MakeTempDir();
  ASSERT_TRUE(MakeCertificate(other));
  client::ClientOptions untrusting;
  untrusting.tls_ca_file = other + "/cert.pem";
  untrusting.max_attempts = 1;
  untrusting.deadline_s = 5;
  EXPECT_EQ(ClientFor(port, untrusting)->ListScenes().status().code(),
            absl::StatusCode::kUnavailable);

  // A missing key file: the server refuses to start and names it.
  c.tls_key_file = dir + "/missing.pem";
  auto bad = NgfServer::Start(c);
  EXPECT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), ::testing::HasSubstr("missing.pem"));
}

}  // namespace
}  // namespace ngf::server::testing
