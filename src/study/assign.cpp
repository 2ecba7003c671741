// The trials of a participant (docs/study.md, "Trials and assignment").
#include <cassert>
#include <numeric>

#include "keypose/study/study.hpp"
#include "study/random_internal.hpp"

namespace keypose::study {

std::vector<Trial> assign(const Study& study, std::size_t participant_number) {
  const std::size_t dances = study.dances.size();
  const std::size_t trials = study.trials_per_participant;
  assert(dances > 0 && trials > 0 && "a study has dances and trials (read_study checks)");
  detail::Xoshiro256ss rng =
      detail::participant_generator(study.randomisation.seed, participant_number);
  std::vector<Trial> out;
  out.reserve(trials);
  std::vector<std::size_t> order(dances);
  for (std::size_t round = 0; out.size() < trials; ++round) {
    std::iota(order.begin(), order.end(), std::size_t{0});
    detail::shuffle(order, rng);
    for (std::size_t k = 0; k < dances && out.size() < trials; ++k) {
      const std::size_t i = order[k];
      const std::size_t a = (participant_number + i + round) % 2;
      Trial t;
      t.index = out.size();
      t.dance = i;
      t.dance_id = study.dances[i].id;
      t.condition_a = study.conditions[a];
      t.condition_b = study.conditions[1 - a];
      t.repeat = round;
      out.push_back(std::move(t));
    }
  }
  return out;
}

}  // namespace keypose::study
