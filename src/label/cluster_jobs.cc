// What a worker rank serves under MPI: the jobs of campaigns and pose maps (common/cluster.h).
#include "label/campaign.h"
#include "label/pose_map.h"

#include <nlohmann/json.hpp>

namespace travsim::label {

void serveClusterJobs() {
  cluster::serve([](const std::string& text) {
    const nlohmann::json job = nlohmann::json::parse(text);
    const std::string kind = job.at("kind");
    const std::string config = job.at("config").dump();
    if (kind == "campaign") return campaignWorkerJob(config);
    if (kind == "settle") return poseMapWorkerJob(config);
    throw cluster::ClusterError("unknown job kind '" + kind + "' (a rank running another travsim version?)");
  });
}

}  // namespace travsim::label
