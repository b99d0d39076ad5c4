// The state directory: kill -9 then restart restores every scene exactly; a second server on
// the same directory loads a scene the first one saved.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "server_fixture.h"

namespace ngf::server::testing {
namespace {

// ngf-server as a child process.
class ServerProcess {
 public:
  // Starts the binary with `args` and reads the port it prints.
  static std::unique_ptr<ServerProcess> Start(const std::vector<std::string>& args) {
    int out[2];
    if (pipe(out) != 0) return nullptr;
    const pid_t pid = fork();
    if (pid == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> argv = {const_cast<char*>(NGF_SERVER_BINARY)};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(NGF_SERVER_BINARY, argv.data());
      _exit(127);
    }
    close(out[1]);
    auto p = std::unique_ptr<ServerProcess>(new ServerProcess(pid));
    FILE* f = fdopen(out[0], "r");
    char line[512];
    if (f != nullptr && fgets(line, sizeof(line), f) != nullptr) {
      const std::string s(line);
      const size_t colon = s.find(':', s.find("listening on"));
      if (colon != std::string::npos) p->port_ = std::atoi(s.c_str() + colon + 1);
    }
    if (f != nullptr) fclose(f);
    return p;
  }
  ~ServerProcess() { Kill(SIGKILL); }
  int port() const { return port_; }
  // Sends `sig` and reaps the child; its exit status.
  int Kill(int sig) {
    if (pid_ <= 0) return -1;
    kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  explicit ServerProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_;
  int port_ = 0;
};

std::string StateBytes(client::NgfClient& c, const std::string& id) {
  v1::SaveSceneRequest save;
  save.set_scene_id(id);
  save.set_return_data(true);
  auto r = c.SaveScene(save);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? r->data() : "";
}

// Waits until the scene's last Observe is on disk.
void WaitDurable(client::NgfClient& c, const std::string& id) {
  for (int i = 0; i < 400; ++i) {
    auto info = c.GetScene(id);
    ASSERT_TRUE(info.ok()) << info.status();
    if (info->saved_views() == static_cast<int64_t>(info->num_views())) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  FAIL() << "scene " << id << " never became durable";
}

TEST(ServerRestartTest, KillNineThenRestartRestoresEverySceneExactly) {
  const std::string dir = ::ngf::testing::MakeTempDir() + "/state";
  const std::vector<std::string> args = {"--address", "127.0.0.1:0", "--state-dir", dir, "--quiet"};
  ::ngf::testing::SphereScene sphere;
  std::map<std::string, std::string> before;
  {
    auto p = ServerProcess::Start(args);
    ASSERT_TRUE(p != nullptr && p->port() > 0);
    auto c = ClientFor(p->port());
    for (int s = 0; s < 2; ++s) {
      const std::string id = absl::StrCat("scene", s);
      v1::CreateSceneRequest req = SmallScene(id);
      api::ToProto(sphere.Render(SphereView(0), 8).intrinsics, req.mutable_intrinsics());
      ASSERT_TRUE(c->CreateScene(req).ok());
      for (int k = 0; k <= s; ++k) {
        ASSERT_TRUE(c->ObserveFrame(id, sphere.Render(SphereView(k), 8)).ok());
      }
      WaitDurable(*c, id);
      before[id] = StateBytes(*c, id);
    }
    const int status = p->Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  auto p = ServerProcess::Start(args);
  ASSERT_TRUE(p != nullptr && p->port() > 0);
  auto c = ClientFor(p->port());
  auto list = c->ListScenes();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->scenes_size(), 2);
  for (const auto& [id, bytes] : before) {
    EXPECT_TRUE(StateBytes(*c, id) == bytes) << id << " was not restored exactly";
    auto info = c->GetScene(id);
    ASSERT_TRUE(info.ok());
    EXPECT_TRUE(info->has_intrinsics()) << "the default intrinsics were lost";
    EXPECT_EQ(info->graspness_model(), "geometric");
  }
  // The restored scene keeps training exactly as the original would have: observe one more
  // frame on it and on a scene loaded from the pre-kill bytes.
  v1::LoadSceneRequest load;
  load.set_scene_id("reference");
  load.set_data(before["scene1"]);
  load.set_graspness(v1::GRASPNESS_GEOMETRIC);
  ASSERT_TRUE(c->LoadScene(load).ok());
  ASSERT_TRUE(c->ObserveFrame("scene1", sphere.Render(SphereView(2), 8)).ok());
  ASSERT_TRUE(c->ObserveFrame("reference", sphere.Render(SphereView(2), 8)).ok());
  EXPECT_TRUE(StateBytes(*c, "scene1") == StateBytes(*c, "reference"));
  // Deleting removes the files; a graceful stop (SIGTERM) writes what is pending.
  ASSERT_TRUE(c->DeleteScene("reference").ok());
  EXPECT_FALSE(std::filesystem::exists(dir + "/reference.ngfscene"));
  const int status = p->Kill(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_TRUE(std::filesystem::exists(dir + "/scene1.ngfscene"));
}

TEST(ServerRestartTest, TwoServersShareAStateDirectory) {
  const std::string dir = ::ngf::testing::MakeTempDir() + "/shared";
  ServerConfig ca = TestConfig();
  ca.state_dir = dir;
  auto a = NgfServer::Start(ca);
  ASSERT_TRUE(a.ok()) << a.status();
  auto b = NgfServer::Start(ca);  // the same folder, another port
  ASSERT_TRUE(b.ok()) << b.status();
  auto client_a = ClientFor((*a)->port());
  auto client_b = ClientFor((*b)->port());
  ::ngf::testing::SphereScene sphere;
  ASSERT_TRUE(client_a->CreateScene(SmallScene("farm-7")).ok());
  ASSERT_TRUE(client_a->ObserveFrame("farm-7", sphere.Render(SphereView(0), 8)).ok());
  v1::SaveSceneRequest save;
  save.set_scene_id("farm-7");
  auto saved = client_a->SaveScene(save);  // to the shared folder, now
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->scene_version(), 1u);
  EXPECT_GT(saved->bytes(), 0u);

  v1::LoadSceneRequest load;
  load.set_scene_id("farm-7");
  load.set_state_file("farm-7");
  auto loaded = client_b->LoadScene(load);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->num_views(), 1u);
  EXPECT_TRUE(StateBytes(*client_a, "farm-7") == StateBytes(*client_b, "farm-7"));
  load.set_state_file("no-such-scene");
  load.set_scene_id("other");
  EXPECT_EQ(client_b->LoadScene(load).status().code(), absl::StatusCode::kNotFound);
}

TEST(ServerRestartTest, ACorruptStateFileIsSkippedAndKept) {
  const std::string dir = ::ngf::testing::MakeTempDir() + "/state";
  std::filesystem::create_directories(dir);
  ::ngf::testing::WriteFileBytes(dir + "/broken.ngfscene", "NGFSCENE but not really");
  ServerConfig c = TestConfig();
  c.state_dir = dir;
  auto server = NgfServer::Start(c);
  ASSERT_TRUE(server.ok()) << server.status();
  EXPECT_EQ((*server)->restored_scenes(), 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/broken.ngfscene"));
  auto list = ClientFor((*server)->port())->ListScenes();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->scenes_size(), 0);
}

}  // namespace
}  // namespace ngf::server::testing
