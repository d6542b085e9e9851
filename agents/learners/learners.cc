#include "agents/learners/learners.h"

#include "agents/a3c/a3c_learner.h"
#include "agents/bc/bc_learner.h"
#include "agents/ddpg/ddpg.h"
#include "agents/gail/gail_learner.h"
#include "agents/ppo/ppo_learner.h"

namespace surgym::agents {

const std::vector<LearnerType>& learners() {
  static const std::vector<LearnerType> list = {
      ppo::learner_type(), ddpg::learner_type(), bc::learner_type(),
      a3c::learner_type(), gail::learner_type(),
  };
  return list;
}

std::string algo_names() {
  std::string names;
  for (const auto& type : learners())
    for (const auto& algo : type.algos) names += (names.empty() ? "" : ", ") + algo;
  return names;
}

const LearnerType& learner_for(const std::string& algo) {
  for (const auto& type : learners())
    for (const auto& name : type.algos)
      if (name == algo) return type;
  throw common::ConfigError("train: unknown algorithm '" + algo + "' (known: " + algo_names() +
                            ")");
}

const LearnerType& learner_of(const common::KeyValues& params) {
  const auto it = params.find("algo");
  return it == params.end() ? learners().front() : learner_for(it->second);
}

}  // namespace surgym::agents
