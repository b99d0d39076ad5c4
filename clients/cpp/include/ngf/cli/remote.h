// What the `ngf` commands that talk to an ngf-server share: the --server / --token-file /
// --tls-ca flags and the client they make.
#ifndef NGF_CLI_REMOTE_H_
#define NGF_CLI_REMOTE_H_

#include <memory>

#include "absl/status/statusor.h"
#include "ngf/cli/args.h"
#include "ngf/client/client.h"

namespace ngf::cli {

// --server HOST:PORT, --token-file FILE (else $NGF_SERVER_TOKEN), --tls-ca FILE,
// --tls-server-name NAME, --deadline S.
FlagSpecs RemoteFlags();
absl::StatusOr<std::unique_ptr<client::NgfClient>> ClientFromArgs(const Args& args);
// "graspness_inconsistency", "random", "close_loop", "affordance", "activenerf",
// "weight_entropy" (scene::PlanPolicyName) as the API's enum.
absl::StatusOr<v1::Policy> PolicyFromName(const std::string& name);
// The RPC's render for a scene::PlanRenderName ("near-surface", "surface", "dense", "full").
absl::StatusOr<v1::PlanRender> PlanRenderFromName(const std::string& name);

}  // namespace ngf::cli

#endif  // NGF_CLI_REMOTE_H_
