#include "ngf/cli/remote.h"

#include <cstdlib>

#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/scene/scene.h"

namespace ngf::cli {

FlagSpecs RemoteFlags() {
  return {{"server", StringFlag()},
          {"token-file", StringFlag()},
          {"tls-ca", StringFlag()},
          {"tls-server-name", StringFlag()},
          {"deadline", NumberFlag(0.001, 86400)}};
}

absl::StatusOr<std::unique_ptr<client::NgfClient>> ClientFromArgs(const Args& args) {
  client::ClientOptions o;
  o.address = args.GetString("server", o.address);
  if (args.Has("token-file")) {
    NGF_ASSIGN_OR_RETURN(std::string token, io::ReadFile(args.GetString("token-file", ""), 4096));
    while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();
    o.token = token;
  } else if (const char* env = std::getenv("NGF_SERVER_TOKEN"); env != nullptr) {
    o.token = env;
  }
  o.tls_ca_file = args.GetString("tls-ca", "");
  o.tls_server_name = args.GetString("tls-server-name", "");
  NGF_ASSIGN_OR_RETURN(o.deadline_s, args.GetDouble("deadline", o.deadline_s));
  return client::NgfClient::Connect(o);
}

absl::StatusOr<v1::Policy> PolicyFromName(const std::string& name) {
  NGF_ASSIGN_OR_RETURN(const scene::PlanPolicy policy, scene::ParsePlanPolicy(name));
  switch (policy) {
    case scene::PlanPolicy::kGraspnessInconsistency:
      return v1::POLICY_GRASPNESS_INCONSISTENCY;
    case scene::PlanPolicy::kRandom:
      return v1::POLICY_RANDOM;
    case scene::PlanPolicy::kCloseLoop:
      return v1::POLICY_CLOSE_LOOP;
    case scene::PlanPolicy::kAffordance:
      return v1::POLICY_AFFORDANCE;
    case scene::PlanPolicy::kActiveNerf:
      return v1::POLICY_ACTIVENERF;
    case scene::PlanPolicy::kWeightEntropy:
      return v1::POLICY_WEIGHT_ENTROPY;
  }
  return absl::InvalidArgumentError(absl::StrCat("--policy: unknown policy '", name, "'"));
}

absl::StatusOr<v1::PlanRender> PlanRenderFromName(const std::string& name) {
  NGF_ASSIGN_OR_RETURN(const scene::PlanRender render, scene::ParsePlanRender(name));
  switch (render) {
    case scene::PlanRender::kNearSurface:
      return v1::PLAN_RENDER_NEAR_SURFACE;
    case scene::PlanRender::kSurface:
      return v1::PLAN_RENDER_SURFACE;
    case scene::PlanRender::kDense:
      return v1::PLAN_RENDER_DENSE;
    case scene::PlanRender::kFull:
      return v1::PLAN_RENDER_FULL;
  }
  return absl::InvalidArgumentError(absl::StrCat("--render: unknown render '", name, "'"));
}

}  // namespace ngf::cli
