// TLS, mutual TLS and bearer tokens on a real in-process server. Certificates are made with
// openssl at test time in a temporary folder (a CA, a server certificate for 127.0.0.1 signed
// by it, a client certificate signed by it, and a client certificate of another CA).
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/auth.h"
#include "server/server.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::server {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Certificates {
 public:
  Certificates() {
    dir_ = fs::temp_directory_path() / ("smoothd-tls-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string d = dir_.string();
    const std::string script =
        "set -e; cd '" + d +
        "'\n"
        "printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > server.ext\n"
        "for ca in ca rogue; do\n"
        "  openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj \"/CN=smoothd test $ca\" "
        "-keyout $ca.key -out $ca.crt\n"
        "done\n"
        "openssl req -newkey rsa:2048 -nodes -subj /CN=127.0.0.1 -keyout server.key -out "
        "server.csr\n"
        "openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 2 "
        "-extfile server.ext -out server.crt\n"
        "for who in client:ca stranger:rogue; do\n"
        "  n=${who%:*}; ca=${who#*:}\n"
        "  openssl req -newkey rsa:2048 -nodes -subj /CN=$n -keyout $n.key -out $n.csr\n"
        "  openssl x509 -req -in $n.csr -CA $ca.crt -CAkey $ca.key -CAcreateserial -days 2 -out "
        "$n.crt\n"
        "done\n";
    std::ofstream(dir_ / "make.sh") << script;
    ok_ = std::system(("bash '" + (dir_ / "make.sh").string() + "' > '" + d + "/openssl.log' 2>&1")
                          .c_str()) == 0;
  }
  ~Certificates() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  bool ok() const { return ok_; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string pem(const std::string& name) const { return Read(dir_ / name); }
  std::string log() const { return Read(dir_ / "openssl.log"); }

 private:
  fs::path dir_;
  bool ok_ = false;
};

const Certificates& Certs() {
  static const Certificates* certs = new Certificates;
  return *certs;
}

std::unique_ptr<SmoothdServer> StartServer(const TlsFiles& tls,
                                           std::vector<std::string> tokens = {}) {
  ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.log_rpcs = false;
  options.tls = tls;
  options.tokens = std::move(tokens);
  absl::StatusOr<std::unique_ptr<SmoothdServer>> server = SmoothdServer::Start(options);
  EXPECT_TRUE(server.ok()) << server.status();
  return server.ok() ? *std::move(server) : nullptr;
}

std::shared_ptr<grpc::Channel> TlsChannel(const SmoothdServer& server, const std::string& ca,
                                          const std::string& cert = "",
                                          const std::string& key = "") {
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = Certs().pem(ca);
  if (!cert.empty()) {
    options.pem_cert_chain = Certs().pem(cert);
    options.pem_private_key = Certs().pem(key);
  }
  return grpc::CreateChannel(server.address(), grpc::SslCredentials(options));
}

grpc::Status Capabilities(const std::shared_ptr<grpc::Channel>& channel,
                          const std::string& authorization = "") {
  auto stub = v1::Smoothd::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  if (!authorization.empty()) context.AddMetadata("authorization", authorization);
  v1::Capabilities caps;
  return stub->GetCapabilities(&context, {}, &caps);
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(Certs().ok()) << "openssl failed:\n" << Certs().log(); }
};

TEST_F(SecurityTest, TlsServesVerifiedClientsAndRefusesPlaintext) {
  auto server = StartServer({Certs().path("server.crt"), Certs().path("server.key"), ""});
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(Capabilities(TlsChannel(*server, "ca.crt")).ok());
  // A plaintext client cannot talk to a TLS port.
  const grpc::Status plaintext =
      Capabilities(grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  EXPECT_EQ(plaintext.error_code(), grpc::StatusCode::UNAVAILABLE) << plaintext.error_message();
  // A client that trusts another CA refuses the server.
  EXPECT_EQ(Capabilities(TlsChannel(*server, "rogue.crt")).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  server->Shutdown(absl::Seconds(1));
}

TEST_F(SecurityTest, MutualTlsNeedsAClientCertificateFromTheClientCa) {
  auto server =
      StartServer({Certs().path("server.crt"), Certs().path("server.key"), Certs().path("ca.crt")});
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(Capabilities(TlsChannel(*server, "ca.crt", "client.crt", "client.key")).ok());
  EXPECT_EQ(Capabilities(TlsChannel(*server, "ca.crt")).error_code(), grpc::StatusCode::UNAVAILABLE)
      << "no client certificate";
  EXPECT_EQ(
      Capabilities(TlsChannel(*server, "ca.crt", "stranger.crt", "stranger.key")).error_code(),
      grpc::StatusCode::UNAVAILABLE)
      << "a certificate of another CA";
  server->Shutdown(absl::Seconds(1));
}

TEST_F(SecurityTest, BadTlsConfigurationNamesTheFlag) {
  ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.tls = {Certs().path("server.crt"), "", ""};
  EXPECT_EQ(SmoothdServer::Start(options).status().message(),
            "--tls_cert and --tls_key: TLS needs both (and --tls_client_ca needs them too)");
  options.tls = {"/nonexistent/cert.pem", Certs().path("server.key"), ""};
  EXPECT_EQ(SmoothdServer::Start(options).status().message(),
            "--tls_cert = \"/nonexistent/cert.pem\": cannot read the file");
}

TEST(TokenTest, CallsNeedTheBearerTokenButHealthStaysOpen) {
  auto server = StartServer({}, {"first-token", "s3cret"});
  ASSERT_NE(server, nullptr);
  auto channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
  const grpc::Status missing = Capabilities(channel);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(missing.error_message(),
            "missing credentials: send metadata \"authorization: Bearer <token>\"");
  const grpc::Status wrong = Capabilities(channel, "Bearer s3cre");
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(wrong.error_message(), "invalid bearer token");
  EXPECT_EQ(Capabilities(channel, "s3cret").error_code(), grpc::StatusCode::UNAUTHENTICATED)
      << "the Bearer scheme is required";
  EXPECT_TRUE(Capabilities(channel, "Bearer s3cret").ok());
  EXPECT_TRUE(Capabilities(channel, "Bearer first-token").ok());

  // The streaming calls check it before anything else.
  auto stub = v1::Smoothd::NewStub(channel);
  {
    grpc::ClientContext context;
    auto stream = stub->StreamFilter(&context);
    stream->WritesDone();
    v1::StreamFilterResponse r;
    while (stream->Read(&r)) {
    }
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    auto stream = stub->SmoothClip(&context);
    stream->WritesDone();
    v1::SmoothClipResponse r;
    while (stream->Read(&r)) {
    }
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // Probes need no token.
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  grpc::health::v1::HealthCheckResponse response;
  ASSERT_TRUE(health->Check(&context, {}, &response).ok());
  EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  server->Shutdown(absl::Seconds(1));
}

TEST(TokenTest, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abcd"));  // A prefix is not a match.
  EXPECT_FALSE(ConstantTimeEquals("", "a"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
}

TEST(TokenTest, TokenFileTakesOneTokenALine) {
  const fs::path file =
      fs::temp_directory_path() / ("smoothd-tokens-" + std::to_string(::getpid()));
  std::ofstream(file) << "# pipeline tokens\n  alpha  \n\nbeta\n";
  absl::StatusOr<std::vector<std::string>> tokens = ReadTokenFile(file.string());
  ASSERT_TRUE(tokens.ok()) << tokens.status();
  EXPECT_EQ(*tokens, (std::vector<std::string>{"alpha", "beta"}));
  std::ofstream(file) << "# nothing\n\n";
  EXPECT_EQ(ReadTokenFile(file.string()).status().message(),
            "--auth_token_file = \"" + file.string() + "\": holds no token (one a line)");
  fs::remove(file);
}

}  // namespace
}  // namespace smoothd::server
